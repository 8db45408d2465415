//! A dense Q-table over indexed states x actions and the Q-learning update (paper Eq. 1).

/// A dense, row-major table of Q-values: one row per state, one column per action.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    n_states: usize,
    n_actions: usize,
    values: Vec<f64>,
}

impl QTable {
    /// A table of zeros. Panics on an empty shape: a learner always has states and actions.
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        assert!(n_states > 0 && n_actions > 0, "a Q-table needs states and actions");
        QTable { n_states, n_actions, values: vec![0.0; n_states * n_actions] }
    }

    /// A table from rows; `None` when the rows are ragged or empty.
    pub fn from_rows(rows: &[Vec<f64>]) -> Option<Self> {
        let n_actions = rows.first()?.len();
        if n_actions == 0 || rows.iter().any(|r| r.len() != n_actions) {
            return None;
        }
        Some(QTable { n_states: rows.len(), n_actions, values: rows.concat() })
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    #[inline]
    pub fn get(&self, state: usize, action: usize) -> f64 {
        self.values[self.index(state, action)]
    }

    #[inline]
    pub fn set(&mut self, state: usize, action: usize, value: f64) {
        let i = self.index(state, action);
        self.values[i] = value;
    }

    /// The Q-values of one state, indexed by action.
    #[inline]
    pub fn row(&self, state: usize) -> &[f64] {
        assert!(state < self.n_states, "state {state} out of range");
        &self.values[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// All values, row-major.
    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    pub fn rows(&self) -> impl Iterator<Item = &[f64]> {
        self.values.chunks_exact(self.n_actions)
    }

    /// The greedy action of a state; ties go to the lowest action index.
    #[inline]
    pub fn greedy(&self, state: usize) -> usize {
        argmax(self.row(state))
    }

    /// max_a Q(state, a).
    #[inline]
    pub fn max(&self, state: usize) -> f64 {
        self.row(state).iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Eq. 1: `Q(s,a) <- Q(s,a) + alpha * (r + gamma * max_a' Q(s',a') - Q(s,a))`.
    /// `next` is `None` for a terminal transition, which bootstraps nothing.
    /// Returns the temporal-difference error.
    #[inline]
    pub fn update(
        &mut self,
        state: usize,
        action: usize,
        reward: f64,
        next: Option<usize>,
        alpha: f64,
        gamma: f64,
    ) -> f64 {
        let target = match next {
            Some(s) => reward + gamma * self.max(s),
            None => reward,
        };
        let i = self.index(state, action);
        let td = target - self.values[i];
        self.values[i] += alpha * td;
        td
    }

    /// True when every value is finite.
    pub fn is_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }

    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.rows().map(<[f64]>::to_vec).collect()
    }

    #[inline]
    fn index(&self, state: usize, action: usize) -> usize {
        assert!(
            state < self.n_states && action < self.n_actions,
            "Q({state}, {action}) is outside a {}x{} table",
            self.n_states,
            self.n_actions
        );
        state * self.n_actions + action
    }
}

/// Index of the largest value; ties go to the lowest index.
#[inline]
pub fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate().skip(1) {
        if *v > values[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn update_follows_eq1() {
        let mut q = QTable::new(2, 2);
        q.set(1, 0, 10.0);
        q.set(1, 1, 4.0);
        let td = q.update(0, 1, 1.0, Some(1), 0.5, 0.9);
        assert_eq!(td, 1.0 + 0.9 * 10.0);
        assert_eq!(q.get(0, 1), 0.5 * 10.0);
    }

    #[test]
    fn terminal_transition_bootstraps_nothing() {
        let mut q = QTable::new(2, 1);
        q.set(1, 0, 1000.0);
        q.update(0, 0, -5.0, None, 1.0, 0.9);
        assert_eq!(q.get(0, 0), -5.0);
    }

    #[test]
    fn greedy_breaks_ties_low() {
        let mut q = QTable::new(1, 3);
        q.set(0, 1, 2.0);
        q.set(0, 2, 2.0);
        assert_eq!(q.greedy(0), 1);
    }

    #[test]
    fn ragged_rows_are_refused() {
        assert!(QTable::from_rows(&[vec![1.0, 2.0], vec![3.0]]).is_none());
        assert!(QTable::from_rows(&[]).is_none());
        let q = QTable::from_rows(&[vec![1.0, 2.0], vec![3.0, 4.0]]).unwrap();
        assert_eq!(q.get(1, 0), 3.0);
        assert_eq!(q.to_rows(), vec![vec![1.0, 2.0], vec![3.0, 4.0]]);
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        // proptest's default case count, from a fixed seed (no failure files).
        #![proptest_config(miro_testkit::proptest_config(256, 0x6d69_726f_5f71_7401))]

        #[test]
        fn update_moves_a_fraction_alpha_towards_the_target(
            old in -1e4f64..1e4, next in proptest::collection::vec(-1e4f64..1e4, 1..4),
            reward in -1e3f64..1e3, alpha in 0.0f64..=1.0, gamma in 0.0f64..=1.0,
            terminal in any::<bool>(),
        ) {
            let mut q = QTable::new(2, next.len());
            q.set(0, 0, old);
            for (a, v) in next.iter().enumerate() {
                q.set(1, a, *v);
            }
            let target = if terminal { reward } else { reward + gamma * q.max(1) };
            let td = q.update(0, 0, reward, (!terminal).then_some(1), alpha, gamma);
            prop_assert!((td - (target - old)).abs() < 1e-9);
            let new = q.get(0, 0);
            prop_assert!(((target - new).abs() - (1.0 - alpha) * (target - old).abs()).abs() < 1e-6);
            // The successor row is never touched.
            prop_assert_eq!(q.row(1), &next[..]);
        }

        #[test]
        fn values_stay_within_the_reward_bound(
            steps in proptest::collection::vec((0usize..3, 0usize..2, -10f64..10.0, 0usize..4), 1..300),
            alpha in 0.01f64..=1.0, gamma in 0.0f64..0.99,
        ) {
            // With |r| <= R and values starting at 0, |Q| never exceeds R / (1 - gamma).
            let bound = 10.0 / (1.0 - gamma) + 1e-9;
            let mut q = QTable::new(3, 2);
            for (s, a, r, n) in steps {
                q.update(s, a, r, (n < 3).then_some(n), alpha, gamma);
                prop_assert!(q.rows().flatten().all(|v| v.abs() <= bound));
            }
        }
    }
}
