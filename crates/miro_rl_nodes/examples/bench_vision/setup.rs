//! The bench's options, the /proc readings, the frames it renders and the publisher that sends
//! them (see `main.rs` for what is measured).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use miro_rl_nodes::msgs::{sensor_msgs, std_msgs};
use miro_rl_store::photo::load_photo;
use miro_vision::camera::CameraModel;
use miro_vision::frame::encode_jpeg;
use miro_vision::stage::{stage, PhotoAt};
use miro_vision::synth::{render, Background};

/// End-to-end face-to-person latency, CPU and memory of the vision node (see the file's docs).
#[derive(Debug, clap::Parser)]
#[command(name = "bench_vision")]
pub struct Opts {
    /// Namespace the vision node runs in.
    #[arg(long, default_value = "/vb", value_parser = |s: &str| Ok::<_, String>(s.trim_end_matches('/').to_string()))]
    pub ns: String,
    /// Timed cycles (no face, then the face until the person message).
    #[arg(long, default_value_t = 40, value_parser = clap::value_parser!(u64).range(1..))]
    pub cycles: u64,
    /// Frames a second per camera.
    #[arg(long, default_value_t = 15.0)]
    pub fps: f64,
    /// Frames without a face before each face, ms (more than the tracks' lost_after).
    #[arg(long = "gap-ms", default_value = "1500", value_parser = millis)]
    pub gap: Duration,
    /// A face with no person message this long is a miss, ms.
    #[arg(long = "timeout-ms", default_value = "5000", value_parser = millis)]
    pub timeout: Duration,
    /// The enrolled person the photos show.
    #[arg(long, default_value = "alice")]
    pub id: String,
    /// Folder with obama2.jpg and obama3.jpg (default: $MIRO_RL_TEST_IMAGES).
    #[arg(long)]
    pub images: Option<PathBuf>,
    /// Photos shown (in turn, one per cycle), in --images.
    /// (obama3.jpg's face is an eighth of its photo's height: at 0.55 m and 0.4 m about 31 px at
    /// 640x360, under the detector's 40 px at detect_width 320, so it is never found there.)
    #[arg(long, default_values_t = ["obama2.jpg".to_string()])]
    pub photo: Vec<String>,
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// m from the camera to the photo.
    #[arg(long, default_value_t = 0.4)]
    pub distance: f64,
    /// m the whole photo spans.
    #[arg(long = "photo-height", default_value_t = 0.55)]
    pub photo_height: f64,
    #[arg(long, default_value_t = 80)]
    pub jpeg_quality: u8,
    /// The vision node's pid, for /proc figures.
    #[arg(long)]
    pub pid: Option<u32>,
    /// Clock ticks a second of /proc/<pid>/stat (getconf CLK_TCK).
    #[arg(long = "clk-tck", default_value_t = 100)]
    pub clk_tck: u64,
    /// Seconds of idle CPU measurement before frames flow.
    #[arg(long = "idle-s", default_value_t = 5.0)]
    pub idle_s: f64,
}

pub fn millis(s: &str) -> Result<Duration, String> {
    s.parse::<u64>().map(Duration::from_millis).map_err(|e| format!("{s:?}: {e}"))
}

/// The options; ROS remappings (`name:=value`) on the command line are left to rosrust.
pub fn opts() -> Opts {
    <Opts as clap::Parser>::parse_from(std::env::args().filter(|a| !a.contains(":=")))
}

pub fn fail(text: impl std::fmt::Display) -> ! {
    eprintln!("bench_vision: {text}");
    std::process::exit(1);
}

/// Nearest-rank percentile of sorted values.
pub fn pct(sorted: &[f64], p: f64) -> f64 {
    let rank = ((p / 100.0) * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

/// utime + stime of a process, in clock ticks.
pub fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the command name (which may contain spaces), from field 3 (state) on.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

/// (VmRSS, VmHWM) in MB (10^6 bytes).
pub fn memory(pid: u32) -> Option<(f64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kb = |key: &str| {
        status.lines().find(|l| l.starts_with(key)).and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
    };
    Some((kb("VmRSS:")? * 1024.0 / 1e6, kb("VmHWM:")? * 1024.0 / 1e6))
}

/// CPU over a window, % of one core.
pub struct CpuWindow {
    pub pid: u32,
    pub ticks: u64,
    pub start: Instant,
}

impl CpuWindow {
    pub fn start(pid: u32) -> Option<Self> {
        Some(CpuWindow { pid, ticks: cpu_ticks(pid)?, start: Instant::now() })
    }

    pub fn percent(&self, hz: u64) -> Option<(f64, f64)> {
        let t = cpu_ticks(self.pid)?;
        let secs = self.start.elapsed().as_secs_f64();
        Some(((t - self.ticks) as f64 / hz as f64 / secs * 100.0, secs))
    }
}

/// Pre-rendered frames: `blank[camera]`, `face[photo][position][camera]`.
pub struct Frames {
    pub blank: [Vec<u8>; 2],
    pub face: Vec<Vec<[Vec<u8>; 2]>>,
}

/// What the main thread asks the publisher to show.
pub const SHOW_BLANK: u64 = u64::MAX;

/// The first face frame of a cycle as it left: (cycle, monotonic time just before send, stamp ns).
pub type Onset = (u64, Instant, i64);

#[derive(Clone, Copy)]
pub struct Status {
    pub at: Instant,
    pub frames: u64,
    pub processed: u64,
    pub recognitions: u64,
    pub frame_ms: f32,
}

pub fn render_frames(o: &Opts) -> Frames {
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
pub fn track_check(tracks: &[(String, u32)], prev: &mut Vec<(String, u32)>, reused: &mut u64, faceless: &mut u64) {
    if tracks.is_empty() {
        *faceless += 1;
    }
    if tracks.iter().any(|t| prev.contains(t)) {
        *reused += 1;
    }
    *prev = tracks.to_vec();
}

pub fn source_of(e: &dyn std::error::Error) -> String {
    e.source().map(|s| s.to_string()).unwrap_or_default()
}

/// What the main thread tells the publisher: what to show (`SHOW_BLANK` or photo*16+position),
/// the cycle whose first face frame it reports on its onsets channel, whether to go on, and how
/// many frames it has sent.
pub struct Shows {
    pub show: Arc<AtomicU64>,
    pub cycle: Arc<AtomicU64>,
    pub running: Arc<AtomicBool>,
    pub published: Arc<AtomicU64>,
}

/// The publisher: both cameras at `fps`, stamped, showing what `shows` says.
pub fn spawn_publisher(
    cams: [rosrust::Publisher<sensor_msgs::CompressedImage>; 2],
    frames: Arc<Frames>,
    fps: f64,
    shows: Shows,
    onset_tx: mpsc::Sender<Onset>,
) -> std::thread::JoinHandle<()> {
    let Shows { show, cycle, running, published } = shows;
    let period = Duration::from_secs_f64(1.0 / fps);
    std::thread::spawn(move || {
        let mut next = Instant::now();
        let mut reported = u64::MAX;
        while running.load(Ordering::SeqCst) {
            // Stamped before `show` is read: a frame stamped after a switch shows what was switched to.
            let stamp = rosrust::now();
            let c = cycle.load(Ordering::SeqCst);
            let what = show.load(Ordering::SeqCst);
            let t0 = Instant::now();
            for (k, cam) in cams.iter().enumerate() {
                let data = if what == SHOW_BLANK {
                    frames.blank[k].clone()
                } else {
                    frames.face[(what / 16) as usize][(what % 16) as usize][k].clone()
                };
                let _ = cam.send(sensor_msgs::CompressedImage {
                    header: std_msgs::Header {
                        seq: 0,
                        stamp,
                        frame_id: ["head_caml_optical", "head_camr_optical"][k].into(),
                    },
                    format: "jpeg".into(),
                    data,
                });
                published.fetch_add(1, Ordering::SeqCst);
            }
            if what != SHOW_BLANK && reported != c {
                reported = c;
                let _ = onset_tx.send((c, t0, stamp.nanos()));
            }
            next += period;
            let now = Instant::now();
            if next > now {
                std::thread::sleep(next - now);
            } else {
                next = now;
            }
        }
    })
}
