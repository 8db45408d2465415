//! bench_vision's options and its parts that are not the run: the frames it shows (rendered once),
//! the vision node's /proc figures, percentiles.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use miro_rl_store::photo::load_photo;
use miro_vision::camera::CameraModel;
use miro_vision::frame::encode_jpeg;
use miro_vision::stage::{stage, PhotoAt};
use miro_vision::synth::{render, Background};

/// End-to-end face-to-person latency, CPU and memory of the vision node (see the file's docs).
#[derive(Debug, clap::Parser)]
#[command(name = "bench_vision")]
pub(crate) struct Opts {
    /// Namespace the vision node runs in.
    #[arg(long, default_value = "/vb", value_parser = |s: &str| Ok::<_, String>(s.trim_end_matches('/').to_string()))]
    pub(crate) ns: String,
    /// Timed cycles (no face, then the face until the person message).
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(1..))]
    pub(crate) cycles: u64,
    /// Frames a second per camera.
    #[arg(long, default_value_t = 15.0)]
    pub(crate) fps: f64,
    /// Frames without a face before each face, ms (more than the tracks' lost_after).
    #[arg(long = "gap-ms", default_value = "1500", value_parser = millis)]
    pub(crate) gap: Duration,
    /// A face with no person message this long is a miss, ms.
    #[arg(long = "timeout-ms", default_value = "5000", value_parser = millis)]
    pub(crate) timeout: Duration,
    /// The enrolled person the photos show.
    #[arg(long, default_value = "alice")]
    pub(crate) id: String,
    /// Folder with obama2.jpg and obama3.jpg (default: $MIRO_RL_TEST_IMAGES).
    #[arg(long)]
    pub(crate) images: Option<PathBuf>,
    /// Photos shown (in turn, one per cycle), in --images.
    /// (obama3.jpg's face is an eighth of its photo's height: at 0.55 m and 0.4 m about 31 px at
    /// 640x360, under the detector's 40 px at detect_width 320, so it is never found there.)
    #[arg(long, default_values_t = ["obama2.jpg".to_string()])]
    pub(crate) photo: Vec<String>,
    #[arg(long, default_value_t = 640)]
    pub(crate) width: u32,
    #[arg(long, default_value_t = 360)]
    pub(crate) height: u32,
    /// m from the camera to the photo.
    #[arg(long, default_value_t = 0.4)]
    pub(crate) distance: f64,
    /// m the whole photo spans.
    #[arg(long = "photo-height", default_value_t = 0.55)]
    pub(crate) photo_height: f64,
    #[arg(long, default_value_t = 80)]
    pub(crate) jpeg_quality: u8,
    /// The vision node's pid, for /proc figures.
    #[arg(long)]
    pub(crate) pid: Option<u32>,
    /// Clock ticks a second of /proc/<pid>/stat (getconf CLK_TCK).
    #[arg(long = "clk-tck", default_value_t = 100)]
    pub(crate) clk_tck: u64,
    /// Seconds of idle CPU measurement before frames flow.
    #[arg(long = "idle-s", default_value_t = 5.0)]
    pub(crate) idle_s: f64,
}

fn millis(s: &str) -> Result<Duration, String> {
    s.parse::<u64>().map(Duration::from_millis).map_err(|e| format!("{s:?}: {e}"))
}

/// The options; ROS remappings (`name:=value`) on the command line are left to rosrust.
pub(crate) fn opts() -> Opts {
    <Opts as clap::Parser>::parse_from(std::env::args().filter(|a| !a.contains(":=")))
}

pub(crate) fn fail(text: impl std::fmt::Display) -> ! {
    eprintln!("bench_vision: {text}");
    std::process::exit(1);
}

/// Nearest-rank percentile of sorted values.
pub(crate) fn pct(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

/// utime + stime of a process, in clock ticks.
pub(crate) fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may contain spaces), from field 3 (state) on.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

/// (VmRSS, VmHWM) in MB (10^6 bytes).
pub(crate) fn memory(pid: u32) -> Option<(f64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb = |key: &str| {
        status.lines().find(|l| l.starts_with(key)).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
    };
    Some((kb("VmRSS:")? * 1024.0 / 1e6, kb("VmHWM:")? * 1024.0 / 1e6))
}

/// CPU over a window, % of one core.
pub(crate) struct CpuWindow {
    pid: u32,
    ticks: u64,
    start: Instant,
}

impl CpuWindow {
    pub(crate) fn start(pid: u32) -> Option<Self> {
        Some(CpuWindow { pid, ticks: cpu_ticks(pid)?, start: Instant::now() })
    }

    pub(crate) fn percent(&self, hz: u64) -> Option<(f64, f64)> {
        let t = cpu_ticks(self.pid)?;
        let secs = self.start.elapsed().as_secs_f64();
        Some(((t - self.ticks) as f64 / hz as f64 / secs * 100.0, secs))
    }
}

/// Pre-rendered frames: `blank[camera]`, `face[photo][position][camera]`.
pub(crate) struct Frames {
    pub(crate) blank: [Vec<u8>; 2],
    pub(crate) face: Vec<Vec<[Vec<u8>; 2]>>,
}

/// What the main thread asks the publisher to show.
pub(crate) const SHOW_BLANK: u64 = u64::MAX;

/// The first face frame of a cycle as it left: (cycle, monotonic time just before send, stamp ns).
pub(crate) type Onset = (u64, Instant, i64);

#[derive(Clone, Copy)]
pub(crate) struct Status {
    pub(crate) at: Instant,
    pub(crate) frames: u64,
    pub(crate) processed: u64,
    pub(crate) recognitions: u64,
    pub(crate) frame_ms: f32,
}

pub(crate) fn render_frames(o: &Opts) -> Frames {
    let dir =
        o.images.clone().or_else(|| std::env::var_os("MIRO_RL_TEST_IMAGES").map(PathBuf::from)).unwrap_or_else(|| {
            fail(
                "no --images and no $MIRO_RL_TEST_IMAGES: where are obama2.jpg and obama3.jpg? (source scripts/env.sh)",
            )
        });
    let photos: Vec<_> = o
        .photo
        .iter()
        .map(|name| load_photo(&dir.join(name)).unwrap_or_else(|e| fail(format!("{e} ({})", source_of(&e)))))
        .collect();
    let model = CameraModel::miro_e(o.width, o.height);
    // Each camera its own wall texture, as the mock's frames differ per camera.
    let bg = |camera: usize| Background { seed: 7 + camera as u64, ..Background::default() };
    let encode = |img| encode_jpeg(&img, o.jpeg_quality).unwrap_or_else(|e| fail(format!("encode: {e}")));
    let blank = [0, 1].map(|c| encode(render(&stage(&model, bg(c), &[], &[]))));
    // The person stands in front of the robot: a little to the right of the left camera's axis and to
    // the left of the right one's (the cameras diverge); a few sideways positions per photo (sway).
    let sway = [-0.04, -0.02, 0.0, 0.02, 0.04];
    let face = photos
        .iter()
        .map(|photo| {
            sway.iter()
                .map(|s| {
                    [0, 1].map(|c| {
                        let side = if c == 0 { -0.05 } else { 0.05 };
                        let at = [o.distance, side + s, 0.0];
                        let scene = stage(&model, bg(c), &[PhotoAt { photo, at, height_m: o.photo_height }], &[]);
                        if scene.faces.is_empty() {
                            fail(format!("the photo at {at:?} is outside a {}x{} frame", o.width, o.height));
                        }
                        encode(render(&scene))
                    })
                })
                .collect()
        })
        .collect();
    Frames { blank, face }
}

/// Counts a cycle whose face tracks include one of the cycle before (the old track was not lost),
/// or that has no face track at all.
pub(crate) fn track_check(
    tracks: &[(String, u32)],
    prev: &mut Vec<(String, u32)>,
    reused: &mut u64,
    faceless: &mut u64,
) {
    if tracks.is_empty() {
        *faceless += 1;
    }
    if tracks.iter().any(|t| prev.contains(t)) {
        *reused += 1;
    }
    *prev = tracks.to_vec();
}

fn source_of(e: &dyn std::error::Error) -> String {
    e.source().map(|s| s.to_string()).unwrap_or_default()
}

/// The last line: what the measured costs of a frame (`f` ms with a new face in view, `gap_ms`
/// without; `fps` per camera) would be on a Raspberry Pi 3B+.
pub(crate) fn print_pi_estimate(f: f64, gap_ms: f64, fps: f64) {
    // Pi 3B+: each stage ~10-20x. A new face is named after confirm_votes = 2 recognitions of one
    // camera's track; the worker alternates the cameras, so ~3 face frames (L, R, L), plus up to one
    // frame already under way when the face appears.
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
        2.0 * fps,
        3.0 * f * 10.0 / 1e3,
        4.0 * f * 20.0 / 1e3
    );
}
