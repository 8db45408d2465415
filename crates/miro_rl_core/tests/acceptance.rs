//! The core's acceptance tests: the paper's energy result over many seeds, convergence to a
//! known optimum, and the engagement learner against the shipped personas.

use miro_rl_core::config::from_yaml;
use miro_rl_core::energy::{self, EnergyFile};
use miro_rl_core::engagement::{EngageAction, EngagementFile, MotionState};
use miro_rl_core::persona::{simulate, Persona};
use miro_rl_core::QTable;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const ENERGY: &str = include_str!("../../../config/energy.yaml");
const ENGAGEMENT: &str = include_str!("../../../config/engagement.yaml");
const PERSONAS: [&str; 2] =
    [include_str!("../../../config/persona_alice.yaml"), include_str!("../../../config/persona_bob.yaml")];

/// The documented number of episodes within which a persona's preferences are learned.
const ENGAGEMENT_EPISODES: u32 = 20;

#[test]
fn shipped_energy_config_is_the_paper_default() {
    let f: EnergyFile = from_yaml(ENERGY, "").unwrap();
    assert_eq!(f.energy, energy::EnergyConfig::default());
}

#[test]
fn threshold_inverts_between_levels_2_and_1_for_95_percent_of_1000_seeds() {
    let cfg = from_yaml::<EnergyFile>(ENERGY, "").unwrap().energy;
    let seeds = 1000u64;
    let mut hits = 0;
    let mut counts = [0u32; 8];
    for seed in 0..seeds {
        let t = energy::train(&cfg, &mut Xoshiro256PlusPlus::seed_from_u64(seed)).table;
        let (play, dock) = energy::playing_q(&t);
        let inverted = energy::paper_inversion(&play, &dock);
        hits += inverted as u32;
        counts[energy::threshold_level(&t).map_or(7, usize::from)] += 1;
    }
    let fraction = hits as f64 / seeds as f64;
    println!("inversion between levels 2 and 1: {hits}/{seeds} seeds = {:.1} %", fraction * 100.0);
    println!("threshold level counts (7 = none): {counts:?}");
    assert!(fraction >= 0.95, "only {:.1} % of seeds", fraction * 100.0);
}

/// A tabular MDP: `mdp[s][a]` lists the outcomes `(probability, next state or None if terminal, reward)`.
type Mdp = [Vec<Vec<(f64, Option<usize>, f64)>>];

/// Value iteration on a tabular MDP given as `next[s][a] = [(probability, next state or None, reward)]`.
fn value_iteration(next: &Mdp, gamma: f64) -> Vec<Vec<f64>> {
    let mut q: Vec<Vec<f64>> = next.iter().map(|row| vec![0.0; row.len()]).collect();
    for _ in 0..10_000 {
        let v: Vec<f64> = q.iter().map(|r| r.iter().copied().fold(f64::NEG_INFINITY, f64::max)).collect();
        for (s, row) in next.iter().enumerate() {
            for (a, outcomes) in row.iter().enumerate() {
                q[s][a] = outcomes.iter().map(|(p, n, r)| p * (r + n.map_or(0.0, |n| gamma * v[n]))).sum();
            }
        }
    }
    q
}

fn q_learn(next: &Mdp, gamma: f64, steps: usize, alpha: impl Fn(u64) -> f64, seed: u64) -> QTable {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut q = QTable::new(next.len(), next[0].len());
    let mut visits = vec![0u64; next.len() * next[0].len()];
    let mut s = 0;
    for _ in 0..steps {
        let a = rng.gen_range(0..next[s].len()); // a uniformly random behaviour policy: off-policy
        let u: f64 = rng.gen();
        let mut acc = 0.0;
        let &(_, n, r) = next[s][a]
            .iter()
            .find(|(p, _, _)| {
                acc += p;
                u < acc
            })
            .unwrap_or(next[s][a].last().unwrap());
        let k = s * next[0].len() + a;
        visits[k] += 1;
        q.update(s, a, r, n, alpha(visits[k]), gamma);
        s = n.unwrap_or(0);
    }
    q
}

#[test]
fn q_learning_reaches_q_star_on_a_deterministic_chain() {
    // Four states in a row; left / right; the right end pays 10 and ends, every move costs 1.
    let mut mdp = vec![];
    for s in 0..4usize {
        let left = vec![(1.0, Some(s.saturating_sub(1)), -1.0)];
        let right = if s == 3 { vec![(1.0, None, 10.0)] } else { vec![(1.0, Some(s + 1), -1.0)] };
        mdp.push(vec![left, right]);
    }
    let gamma = 0.9;
    let star = value_iteration(&mdp, gamma);
    let q = q_learn(&mdp, gamma, 200_000, |_| 0.5, 1);
    for (s, row) in star.iter().enumerate() {
        for (a, v) in row.iter().enumerate() {
            assert!((q.get(s, a) - v).abs() < 1e-9, "Q({s},{a}) = {} vs Q* {v}", q.get(s, a));
        }
    }
    assert_eq!(q.greedy(0), 1);
}

#[test]
fn q_learning_reaches_q_star_on_the_recycling_robot() {
    // Sutton & Barto's recycling robot: states high (0) / low (1); actions search, wait, recharge.
    let (alpha_p, beta, r_search, r_wait) = (0.7, 0.4, 4.0, 1.0);
    let mdp = vec![
        vec![
            vec![(alpha_p, Some(0), r_search), (1.0 - alpha_p, Some(1), r_search)],
            vec![(1.0, Some(0), r_wait)],
            vec![(1.0, Some(0), 0.0)],
        ],
        vec![
            vec![(beta, Some(1), r_search), (1.0 - beta, Some(0), -3.0)],
            vec![(1.0, Some(1), r_wait)],
            vec![(1.0, Some(0), 0.0)],
        ],
    ];
    let gamma = 0.9;
    let star = value_iteration(&mdp, gamma);
    // A decaying learning rate (1 / visits^0.7) satisfies Robbins-Monro: convergence w.p. 1.
    let q = q_learn(&mdp, gamma, 2_000_000, |n| 1.0 / (n as f64).powf(0.7), 2);
    for (s, row) in star.iter().enumerate() {
        for (a, v) in row.iter().enumerate() {
            let err = (q.get(s, a) - v).abs() / v.abs();
            assert!(err < 0.01, "Q({s},{a}) = {} vs Q* {v}", q.get(s, a));
        }
        assert_eq!(q.greedy(s), star[s].iter().enumerate().fold(0, |b, (i, x)| if *x > star[s][b] { i } else { b }));
    }
}

fn personas() -> Vec<Persona> {
    PERSONAS.iter().map(|t| from_yaml::<Persona>(t, "").unwrap()).collect()
}

#[test]
fn engagement_learns_each_personas_preferences() {
    let cfg = from_yaml::<EngagementFile>(ENGAGEMENT, "").unwrap().engagement;
    let seeds = 1000u64;
    for persona in personas() {
        let mut ok = 0;
        for seed in 0..seeds {
            let (_, records) =
                simulate(&cfg, &persona, ENGAGEMENT_EPISODES, &mut Xoshiro256PlusPlus::seed_from_u64(seed));
            let last = records.last().unwrap();
            // Every state the robot acted in during the final episode, whose favourite is known.
            let all = MotionState::ALL
                .iter()
                .filter(|s| last.visits[**s as usize] > 0)
                .all(|s| persona.likes.get(s).is_none_or(|a| last.probabilities[*s as usize][*a as usize] > 0.6));
            ok += all as u32;
        }
        println!("{}: preferred action above 0.6 in every visited state after {ENGAGEMENT_EPISODES} episodes for {ok}/{seeds} seeds", persona.name);
        assert!(ok as f64 >= 0.95 * seeds as f64, "{}: {ok}/{seeds}", persona.name);
    }
}

#[test]
fn the_two_personas_end_with_different_greedy_actions() {
    let cfg = from_yaml::<EngagementFile>(ENGAGEMENT, "").unwrap().engagement;
    let greedy: Vec<Vec<EngageAction>> = personas()
        .iter()
        .map(|p| {
            let (learner, _) = simulate(&cfg, p, ENGAGEMENT_EPISODES, &mut Xoshiro256PlusPlus::seed_from_u64(9));
            let m = learner.model(&p.name).unwrap();
            MotionState::ALL.iter().map(|s| EngageAction::from_index(m.table.greedy(*s as usize)).unwrap()).collect()
        })
        .collect();
    assert_eq!(greedy[0][0], EngageAction::TrackBall, "alice starts with a ball");
    assert_eq!(greedy[1][0], EngageAction::DetectFace, "bob starts with his face");
    assert_ne!(greedy[0], greedy[1]);
}
