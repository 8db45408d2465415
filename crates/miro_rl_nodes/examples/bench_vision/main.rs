//! End-to-end benchmark of the vision node on loopback (used by scripts/bench-vision.sh; run it
//! against a vision node already started in namespace `--ns` with a gallery in which `--id` is
//! enrolled, e.g. alice from obama.jpg).
//!
//! At start it renders, once, with `miro_vision::stage` + `synth` (the mock robot's renderer), JPEG
//! frames at `--width` x `--height` (640x360): frames with no face, and frames with a face photo
//! (`--photo`, default obama2.jpg, from `--images`) at `--distance` (0.4 m) spanning
//! `--photo-height` (0.55 m), as config/mock_cameras.yaml shows a person (a face of ~80 px); a few
//! sideways positions per photo. (obama3.jpg, the mock's other photo of alice, has a face an
//! eighth of the photo tall: ~31 px at that size, below what the detector finds at detect_width
//! 320, so `--photo obama3.jpg` misses every cycle.) It then
//! publishes them on `<ns>/sensors/caml/compressed` and `camr/compressed` at `--fps` (15) each, in
//! cycles:
//!
//! - `--gap-ms` (1500) of frames without a face: the node's old face track is lost (tracks
//!   `lost_after` 1 s in config/vision.yaml), so the next face is a new track;
//! - then the face, until the first `<ns>/person` with id `--id` stamped at or after the first face
//!   frame of the cycle arrives (the node stamps `person` with the frame's stamp), or
//!   `--timeout-ms` (5000) passes: a miss.
//!
//! **Latency** = from just before the first face frame of the cycle is published (monotonic clock
//! of this process) to that `person` message's arrival here: transport of the frame, the node's
//! frame skipping (newest frame per camera, at most `~max_rate` per camera), decode, detection,
//! the track's recognitions until its identity is confirmed (`confirm_votes`), and the `person`
//! message back. One warm-up cycle is run first and not counted.
//!
//! With `--pid` (the vision node's own process: run it with MIRO_RL_SUPERVISE=0) it also reads
//! /proc/<pid>/status (VmRSS, VmHWM) idle (models loaded, no frames yet) and after the run, and
//! /proc/<pid>/stat (utime + stime, `--clk-tck` ticks a second) over the idle window and over the
//! run (frames flowing on both cameras). From `<ns>/vision/status`: frames received, processed
//! (the rest skipped) and mean_frame_ms.
//!
//! Raspberry Pi 3B+ (32-bit ARM, ~10-20x slower per stage than this x86 box): a 640x360 frame that
//! costs F ms here costs ~10-20 F there, so the node cannot look at 2 x 15 frames a second. It keeps
//! up by design rather than by speed: the worker keeps only the newest frame of each camera (older
//! ones are dropped, never queued, so latency does not grow with time), looks at most `~max_rate`
//! (10 Hz) per camera, detects at 320 px wide (`detector/detect_width`), and runs the face encoder
//! per track (a new or unconfirmed track until `confirm_votes` agree, then every `recheck_after`
//! 3 s), not per face per frame. The cost of a new face on the Pi is then a few frame times
//! (`confirm_votes` recognitions on one camera, the other camera's frame in between): the last line
//! this prints estimates it from the measured figures.
//!
//! Usage: bench_vision [--ns /vb] [--cycles 40] [--fps 15] [--gap-ms 1500] [--timeout-ms 5000]
//!        [--id alice] [--images DIR] [--pid PID] [--clk-tck 100]

mod setup;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use miro_rl_nodes::msgs::{miro_rl_msgs, sensor_msgs};
use miro_vision::camera::CameraModel;
use setup::*;

fn main() {
    let o = opts();
    let t_render = Instant::now();
    let frames = Arc::new(render_frames(&o));
    let render_s = t_render.elapsed().as_secs_f64();
    let kb = |v: &[u8]| v.len() as f64 / 1024.0;
    let face_px = CameraModel::miro_e(o.width, o.height).focal_px * o.photo_height / o.distance;
    println!(
        "frames: {}x{} JPEG q{}, rendered once in {:.2} s: no face {:.0} KB, face ({} photos x {} positions) {:.0} KB; \
         photo {:.0} px tall at {} m",
        o.width,
        o.height,
        o.jpeg_quality,
        render_s,
        kb(&frames.blank[0]),
        frames.face.len(),
        frames.face[0].len(),
        kb(&frames.face[0][0][0]),
        face_px,
        o.distance
    );

    if let Err(e) = rosrust::try_init("bench_vision") {
        fail(format!("cannot reach the ROS master: {e}"));
    }
    let ns = &o.ns;
    let (person_tx, person_rx) = mpsc::channel::<(String, i64, Instant)>();
    let _person = rosrust::subscribe(&format!("{ns}/person"), 100, move |m: miro_rl_msgs::Person| {
        let _ = person_tx.send((m.id, m.header.stamp.nanos(), Instant::now()));
    })
    .unwrap_or_else(|e| fail(format!("subscribe person: {e}")));
    let statuses: Arc<Mutex<Vec<Status>>> = Arc::default();
    let s = statuses.clone();
    let _status = rosrust::subscribe(&format!("{ns}/vision/status"), 10, move |m: miro_rl_msgs::VisionStatus| {
        s.lock().unwrap().push(Status {
            at: Instant::now(),
            frames: m.frames,
            processed: m.processed,
            recognitions: m.recognitions,
            frame_ms: m.mean_frame_ms,
        });
    })
    .unwrap_or_else(|e| fail(format!("subscribe vision/status: {e}")));
    // Faces: (camera, track) of every face in frames stamped at or after the current cycle's onset.
    let onset_stamp = Arc::new(AtomicU64::new(u64::MAX));
    let cycle_tracks: Arc<Mutex<Vec<(String, u32)>>> = Arc::default();
    // The last face reported in the cycle (id or "" not yet recognised, distance), and frames with a face.
    let cycle_last: Arc<Mutex<(String, f32, u64)>> = Arc::default();
    let (os, ct, cl) = (onset_stamp.clone(), cycle_tracks.clone(), cycle_last.clone());
    let _faces = rosrust::subscribe(&format!("{ns}/faces"), 100, move |m: miro_rl_msgs::Faces| {
        if m.header.stamp.nanos() as u64 >= os.load(Ordering::SeqCst) {
            let mut t = ct.lock().unwrap();
            if let Some(f) = m.faces.first() {
                let mut l = cl.lock().unwrap();
                *l = (f.id.clone(), f.distance, l.2 + 1);
            }
            for f in &m.faces {
                if !t.contains(&(m.camera.clone(), f.track)) {
                    t.push((m.camera.clone(), f.track));
                }
            }
        }
    })
    .unwrap_or_else(|e| fail(format!("subscribe faces: {e}")));
    let cams = ["caml", "camr"].map(|c| {
        rosrust::publish::<sensor_msgs::CompressedImage>(&format!("{ns}/sensors/{c}/compressed"), 4)
            .unwrap_or_else(|e| fail(format!("advertise {c}: {e}")))
    });
    // The node subscribes the cameras once its models are loaded (wait_for_subscribers returns at once
    // while the master knows of no subscriber).
    let start = Instant::now();
    for (c, p) in cams.iter().enumerate() {
        while p.subscriber_count() == 0 {
            if start.elapsed() > Duration::from_secs(120) {
                fail(format!("the vision node does not subscribe to {ns}/sensors/{}/compressed", ["caml", "camr"][c]));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    // The node is up with its models loaded once its latched status arrives.
    let start = Instant::now();
    while statuses.lock().unwrap().is_empty() {
        if start.elapsed() > Duration::from_secs(60) {
            fail(format!("no {ns}/vision/status within 60 s"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));

    // Idle: models loaded, no frames yet.
    let idle_mem = o.pid.and_then(memory);
    let idle_cpu = o.pid.and_then(CpuWindow::start).map(|w| {
        std::thread::sleep(Duration::from_secs_f64(o.idle_s));
        w.percent(o.clk_tck)
    });
    let status0 = *statuses.lock().unwrap().last().unwrap();

    // The publisher: both cameras at --fps; `show` picks the frames (SHOW_BLANK or photo*16+position),
    // `cycle` the cycle whose first face frame is reported on `onsets`.
    let show = Arc::new(AtomicU64::new(SHOW_BLANK));
    let cycle = Arc::new(AtomicU64::new(0));
    let running = Arc::new(AtomicBool::new(true));
    let published = Arc::new(AtomicU64::new(0));
    let (onset_tx, onset_rx) = mpsc::channel::<Onset>();
    let publisher = spawn_publisher(
        cams,
        frames.clone(),
        o.fps,
        Shows { show: show.clone(), cycle: cycle.clone(), running: running.clone(), published: published.clone() },
        onset_tx,
    );

    let run_cpu = o.pid.and_then(CpuWindow::start);
    let run_start = Instant::now();
    let mut latencies = Vec::new();
    let mut warmup_ms = None;
    let mut misses = 0u64;
    let mut wrong: Vec<String> = Vec::new(); // other ids named for the face
    let mut false_in_gap = 0u64; // persons stamped from no-face frames
    let mut reused_tracks = 0u64; // cycles whose face continued a track of the cycle before
    let mut faceless = 0u64; // cycles with no face in `faces`
    let mut prev_tracks: Vec<(String, u32)> = Vec::new();
    let npos = frames.face[0].len() as u64;
    let mut per_photo: std::collections::BTreeMap<String, (u64, u64)> = Default::default();
    // CPU ticks and seconds in the face phases and in the gaps (no face).
    let (mut face_cpu, mut gap_cpu) = ((0u64, 0f64), (0u64, 0f64));
    let mut phase_at = Instant::now();
    let mut phase_ticks = o.pid.and_then(cpu_ticks);
    for c in 0..=o.cycles {
        // No face: the old track is lost.
        show.store(SHOW_BLANK, Ordering::SeqCst);
        let gap_start = rosrust::now().nanos();
        let gap_end = Instant::now() + o.gap;
        while let Ok((id, stamp, _)) = person_rx.recv_timeout(gap_end.saturating_duration_since(Instant::now())) {
            if stamp >= gap_start && id == o.id {
                false_in_gap += 1;
            }
        }
        // The face, until the person message.
        let photo = c % frames.face.len() as u64;
        let pos = (c / frames.face.len() as u64) % npos;
        cycle.store(c, Ordering::SeqCst);
        // The previous cycle's face tracks (faces stamped from its onset on: its face frames, then the
        // gap's frames, which show none), taken now so that late faces messages are counted.
        if c > 0 {
            let tracks = std::mem::take(&mut *cycle_tracks.lock().unwrap());
            track_check(&tracks, &mut prev_tracks, &mut reused_tracks, &mut faceless);
        }
        show.store(photo * 16 + pos, Ordering::SeqCst);
        let gap_ticks = o.pid.and_then(cpu_ticks);
        if let (Some(a), Some(b)) = (phase_ticks, gap_ticks) {
            gap_cpu.0 += b - a;
            gap_cpu.1 += phase_at.elapsed().as_secs_f64();
        }
        phase_at = Instant::now();
        phase_ticks = gap_ticks;
        let (oc, t0, stamp0) =
            onset_rx.recv_timeout(Duration::from_secs(2)).unwrap_or_else(|_| fail("publisher stalled"));
        assert_eq!(oc, c);
        onset_stamp.store(stamp0 as u64, Ordering::SeqCst);
        let deadline = t0 + o.timeout;
        let mut got = None;
        while let Ok((id, stamp, at)) = person_rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            if stamp < stamp0 {
                if stamp >= gap_start && id == o.id {
                    false_in_gap += 1;
                }
                continue;
            }
            if id == o.id {
                got = Some((at - t0).as_secs_f64() * 1e3);
                break;
            }
            wrong.push(id);
        }
        let face_ticks = o.pid.and_then(cpu_ticks);
        if let (Some(a), Some(b)) = (phase_ticks, face_ticks) {
            face_cpu.0 += b - a;
            face_cpu.1 += phase_at.elapsed().as_secs_f64();
        }
        phase_at = Instant::now();
        phase_ticks = face_ticks;
        let (last_id, last_d, with_face) = cycle_last.lock().unwrap().clone();
        *cycle_last.lock().unwrap() = Default::default();
        let name = &o.photo[photo as usize];
        eprintln!(
            "cycle {c}: {name} position {pos}: {}; by then {with_face} faces messages with a face, last id \
             {last_id:?} distance {last_d:.3}",
            got.map(|m| format!("{m:.1} ms")).unwrap_or_else(|| "miss".into())
        );
        let e = per_photo.entry(name.clone()).or_insert((0u64, 0u64));
        if c > 0 {
            if got.is_some() {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
        match (c, got) {
            (0, g) => warmup_ms = g,
            (_, Some(ms)) => latencies.push(ms),
            (_, None) => misses += 1,
        }
    }
    // A last gap, then the figures.
    show.store(SHOW_BLANK, Ordering::SeqCst);
    std::thread::sleep(Duration::from_millis(500));
    let tracks = std::mem::take(&mut *cycle_tracks.lock().unwrap());
    track_check(&tracks, &mut prev_tracks, &mut reused_tracks, &mut faceless);
    let run_cpu = run_cpu.and_then(|w| w.percent(o.clk_tck));
    let run_s = run_start.elapsed().as_secs_f64();
    running.store(false, Ordering::SeqCst);
    let _ = publisher.join();
    let sent = published.load(Ordering::SeqCst);
    let run_mem = o.pid.and_then(memory);
    // A status that counts every frame sent (the node publishes it at ~status_rate).
    let stopped = Instant::now();
    let status1 = loop {
        let last = *statuses.lock().unwrap().last().unwrap();
        if last.at > stopped + Duration::from_millis(100) || stopped.elapsed() > Duration::from_secs(5) {
            break last;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let run_statuses: Vec<Status> = statuses.lock().unwrap().iter().filter(|s| s.at > run_start).copied().collect();

    // The report.
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "run: {} timed cycles (+1 warm-up) in {:.1} s: {} ms without a face, then {} until `person` {}; \
         {} fps per camera, both cameras; load average now: {}",
        o.cycles,
        run_s,
        o.gap.as_millis(),
        o.photo.join("/"),
        o.id,
        o.fps,
        load.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
    );
    let mut ms = latencies.clone();
    ms.sort_by(|a, b| a.total_cmp(b));
    if ms.is_empty() {
        println!("face->person: n=0 misses={misses}");
    } else {
        let mean = ms.iter().sum::<f64>() / ms.len() as f64;
        println!(
            "face->person: n={} p50={:.1} p90={:.1} p99={:.1} max={:.1} min={:.1} mean={:.1} ms; misses={misses} \
             (no {} within {} ms); warm-up cycle {}",
            ms.len(),
            pct(&ms, 50.0),
            pct(&ms, 90.0),
            pct(&ms, 99.0),
            ms[ms.len() - 1],
            ms[0],
            mean,
            o.id,
            o.timeout.as_millis(),
            warmup_ms.map(|m| format!("{m:.1} ms (not counted)")).unwrap_or_else(|| "missed".into())
        );
    }
    println!(
        "checks: other ids named for the face: {} {:?}; {} from frames without a face: {false_in_gap}; \
         cycles whose face continued the previous cycle's track: {reused_tracks} (no face on `faces`: \
         {faceless})",
        wrong.len(),
        {
            let mut w = wrong.clone();
            w.sort();
            w.dedup();
            w
        },
        o.id
    );
    println!(
        "per photo (named, missed): {}",
        per_photo.iter().map(|(k, (h, m))| format!("{k} {h}/{m}")).collect::<Vec<_>>().join(", ")
    );
    let frames_in = status1.frames - status0.frames;
    let processed = status1.processed - status0.processed;
    println!(
        "frames: sent {sent} (both cameras), the node received {frames_in}, processed {processed} ({:.0} %), \
         skipped {} (newest frame per camera only, at most ~max_rate per camera); {:.1} processed/s; \
         {} recognitions (face encodings)",
        processed as f64 / frames_in.max(1) as f64 * 100.0,
        frames_in.saturating_sub(processed),
        processed as f64 / run_s,
        status1.recognitions - status0.recognitions
    );
    let mut fms: Vec<f64> = run_statuses.iter().map(|s| s.frame_ms as f64).collect();
    fms.sort_by(|a, b| a.total_cmp(b));
    if !fms.is_empty() {
        println!(
            "mean_frame_ms (vision/status, EWMA over processed frames): final {:.1}, over the run's {} statuses \
             min {:.1} median {:.1} max {:.1}",
            status1.frame_ms,
            fms.len(),
            fms[0],
            pct(&fms, 50.0),
            fms[fms.len() - 1]
        );
    }
    match o.pid {
        Some(pid) => {
            let mem = |m: Option<(f64, f64)>| {
                m.map(|(r, h)| format!("VmRSS {r:.1} MB, VmHWM {h:.1} MB")).unwrap_or_else(|| "n/a".into())
            };
            let cpu = |c: Option<(f64, f64)>| {
                c.map(|(p, s)| format!("{p:.1} % of one core over {s:.1} s")).unwrap_or_else(|| "n/a".into())
            };
            println!("vision node (pid {pid}) idle, models loaded: {}; CPU {}", mem(idle_mem), cpu(idle_cpu.flatten()));
            println!(
                "vision node after the run: {}; CPU while frames flow ({} fps x 2 cameras): {}",
                mem(run_mem),
                o.fps,
                cpu(run_cpu)
            );
        }
        None => println!("vision node: no --pid, no /proc figures"),
    }
    let p99 = if ms.is_empty() { f64::INFINITY } else { pct(&ms, 99.0) };
    println!(
        "target: face->person p99 < 300 ms at {} fps: {:.1} ms, {misses} misses -> {}",
        o.fps,
        p99,
        if p99 < 300.0 && misses == 0 { "PASS" } else { "FAIL" }
    );
    // Per processed frame: CPU of the node (all its threads) over each kind of phase, divided by the
    // frames it processed then (the processing rate is steady: set by the frame cadence and max_rate).
    let rate = processed as f64 / run_s;
    let per_frame = |(ticks, secs): (u64, f64)| ticks as f64 / o.clk_tck as f64 * 1e3 / (secs * rate).max(1.0);
    let (face_ms, gap_ms) = (per_frame(face_cpu), per_frame(gap_cpu));
    if o.pid.is_some() {
        println!(
            "CPU per processed frame (utime+stime / frames processed): {face_ms:.1} ms with the new face in view \
             ({:.1} s in all), {gap_ms:.1} ms without a face ({:.1} s)",
            face_cpu.1, gap_cpu.1
        );
    }
    // Pi 3B+: each stage ~10-20x. A new face is named after confirm_votes = 2 recognitions of one
    // camera's track; the worker alternates the cameras, so ~3 face frames (L, R, L), plus up to one
    // frame already under way when the face appears.
    let f = if o.pid.is_some() { face_ms } else { status1.frame_ms as f64 };
    println!(
        "Pi 3B+ (expected, not measured; 10-20x slower per stage): a frame with a new face ~{:.2}-{:.2} s, one \
         without ~{:.0}-{:.0} ms, so it looks at ~{:.1}-{:.1} of the {} frames/s sent; it keeps up by taking only \
         the newest frame per camera (older ones dropped, never queued, so latency does not build up), at most \
         ~max_rate per camera, detecting at 320 px wide and recognising per track (new or unconfirmed tracks, \
         confirmed ones every 3 s, at most 2 a frame), not per face per frame: a new face reaches `person` after \
         ~3-4 such frames, ~{:.1}-{:.1} s",
        f * 10.0 / 1e3,
        f * 20.0 / 1e3,
        gap_ms * 10.0,
        gap_ms * 20.0,
        1000.0 / (gap_ms.max(0.1) * 20.0),
        1000.0 / (gap_ms.max(0.1) * 10.0),
        2.0 * o.fps,
        3.0 * f * 10.0 / 1e3,
        4.0 * f * 20.0 / 1e3
    );
}
