//! Cost of the hearing per 500-sample block (25 ms of audio), quiet and with an event, and
//! the synth's cost per block (the mock robot makes 40 a second). Prints its figures. The
//! machine may be shared: medians are the robust figure; maxima show the scheduler's preemptions.
//! An event block cannot come 40 times a second (the refractory time is 0.5 s): the whole-stream
//! line is the load that matters.
//!
//! `cargo bench -p miro_hearing --bench hearing`

use std::hint::black_box;
use std::time::{Duration, Instant};

use miro_hearing::synth::level_for_snr;
use miro_hearing::{Event, Hearing, HearingConfig, Input, MicArray, Refine, RobotPose, Source, Synth, SynthConfig};
use miro_rl_core::time::RosTime;

const BLOCKS_PER_SECOND: f64 = 40.0;

struct Times(Vec<Duration>);

impl Times {
    fn report(&mut self, name: &str) {
        self.0.sort();
        let n = self.0.len().max(1);
        let mean = self.0.iter().sum::<Duration>().as_secs_f64() / n as f64;
        let p99 = self.0[(n * 99 / 100).min(n - 1)].as_secs_f64();
        let median = self.0[n / 2].as_secs_f64();
        let max = self.0.last().copied().unwrap_or_default().as_secs_f64();
        println!(
            "{name:<48} n={n:>5}  median {:>7.1} us  mean {:>7.1} us  p99 {:>8.1} us  max {:>8.1} us  (median x 40/s = {:.3} % of a core)",
            median * 1e6,
            mean * 1e6,
            p99 * 1e6,
            max * 1e6,
            100.0 * median * BLOCKS_PER_SECOND
        );
    }
}

fn blocks(seconds: f64, clap_every: Option<f64>, seed: u64) -> Vec<[i16; 2000]> {
    let cfg = SynthConfig::default();
    let h = MicArray::miro_e().ear_height();
    let pose = RobotPose::default();
    let mut sources = Vec::new();
    if let Some(dt) = clap_every {
        let mut t = 0.5;
        let mut k = 0;
        while t < seconds {
            let az = (k as f64 * 37.0 % 160.0 - 80.0).to_radians();
            sources.push(Source::noise_burst(pose.point_at(az, 1.5, h), t, 0.15, level_for_snr(20.0, 100.0, 1.5), k));
            t += dt;
            k += 1;
        }
    }
    let mut s = Synth::new(cfg, seed);
    let n = (seconds * BLOCKS_PER_SECOND) as usize;
    (0..n)
        .map(|_| {
            let t = s.time();
            let near: Vec<Source> = sources.iter().filter(|x| (x.start - t).abs() < 0.5).cloned().collect();
            s.block(&near, &pose)
        })
        .collect()
}

fn run(cfg: &HearingConfig, data: &[[i16; 2000]], label: &str) {
    let mut h = Hearing::new(cfg.clone());
    let (mut quiet, mut event) = (Times(Vec::new()), Times(Vec::new()));
    let mut events = Vec::new();
    let start = Instant::now();
    for (k, b) in data.iter().enumerate() {
        events.clear();
        let t = Instant::now();
        h.handle(Input::Mics(black_box(b)), RosTime::from_secs((k + 1) as f64 / BLOCKS_PER_SECOND), &mut events);
        let dt = t.elapsed();
        if events.iter().any(|e| matches!(e, Event::Sound(_))) {
            event.0.push(dt);
        } else {
            quiet.0.push(dt);
        }
    }
    let total = start.elapsed().as_secs_f64();
    quiet.report(&format!("{label}: block without a sound event"));
    if !event.0.is_empty() {
        event.report(&format!("{label}: block that completes an event"));
    }
    let audio = data.len() as f64 / BLOCKS_PER_SECOND;
    println!(
        "{label}: whole stream {:.1} s of audio in {:.1} ms = {:.3} % of one core ({} sounds)",
        audio,
        total * 1e3,
        100.0 * total / audio,
        h.stats().sounds
    );
}

fn main() {
    let quiet = blocks(60.0, None, 1);
    let claps = blocks(60.0, Some(0.6), 2);
    let cfg = HearingConfig::default();
    println!("hearing, default config (window {}, refine {:?}):", cfg.window, cfg.refine);
    run(&cfg, &quiet, "quiet room");
    run(&cfg, &claps, "a clap every 0.6 s");
    let par = HearingConfig { refine: Refine::Parabolic, ..HearingConfig::default() };
    run(&par, &claps, "parabolic, a clap every 0.6 s");
    let big = HearingConfig { window: 4096, ..HearingConfig::default() };
    run(&big, &claps, "window 4096, a clap every 0.6 s");

    // The synth, as the mock robot would run it: noise plus one source in range.
    let h = MicArray::miro_e().ear_height();
    let pose = RobotPose::default();
    let src = [Source::voice(pose.point_at(0.5, 1.5, h), 0.0, 100.0, 3000.0, 180.0)];
    let mut s = Synth::new(SynthConfig::default(), 3);
    let mut t = Times(Vec::new());
    for _ in 0..2000 {
        let i = Instant::now();
        black_box(s.block(black_box(&src), &pose));
        t.0.push(i.elapsed());
    }
    t.report("synth: noise + one voice source");
    let mut t = Times(Vec::new());
    for _ in 0..2000 {
        let i = Instant::now();
        black_box(s.block(&[], &pose));
        t.0.push(i.elapsed());
    }
    t.report("synth: noise only");
    println!("Expect about 10-20x these times on a Raspberry Pi 3B+ (32-bit ARM).");
}
