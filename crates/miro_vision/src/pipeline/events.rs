//! What goes into the pipeline ([`Input`]) and what comes out ([`Event`], [`FaceReport`], and the
//! refusals of frames and enroll requests).

use image::RgbImage;
use serde::Serialize;

use miro_rl_core::engagement::GUEST;
use miro_rl_core::time::{RosTime, WallTime};

use super::Camera;
use crate::face::{EncodeError, FaceBox};

#[derive(Debug, Clone, PartialEq)]
pub enum Input {
    /// A decoded frame at full resolution; `stamp` is its header time (copied into the events).
    Frame {
        camera: Camera,
        stamp: RosTime,
        image: RgbImage,
    },
    /// Enroll the single face in view as `id` over `duration` seconds (of the pipeline's clock) (added to any embeddings
    /// `id` already has: forget first to replace them).
    Enroll {
        id: String,
        duration: f64,
    },
    /// Cancel a running enrollment (nothing is added).
    CancelEnroll,
    /// Delete a person from the gallery.
    Forget {
        id: String,
    },
    Tick,
}

/// One face in one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceReport {
    pub camera: Camera,
    pub bbox: FaceBox,
    /// The detector's score.
    pub score: f64,
    pub track: u64,
    /// The track's smoothed identity: the person, or `None` for a guest (or not yet recognised).
    pub id: Option<String>,
    /// False until the track has been recognised once.
    pub recognised: bool,
    /// True once the identity has enough agreeing votes.
    pub confirmed: bool,
    /// Mean distance of the votes for the identity (infinite before any).
    pub distance: f32,
    /// Confidence in the identity, in [0, 1].
    pub confidence: f32,
}

impl FaceReport {
    /// The person's id, or `_guest`.
    pub fn label(&self) -> &str {
        self.id.as_deref().unwrap_or(GUEST)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameRefusal {
    #[error("the frame is empty ({0}x{1})")]
    Empty(u32, u32),
    #[error("the frame is {0}x{1}, larger than the {2}x{3} allowed")]
    TooLarge(u32, u32, u32, u32),
    #[error("the frame stamp {0} is not finite")]
    BadStamp(RosTime),
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnrollRefusal {
    #[error("{0}")]
    BadId(String),
    #[error("duration {0} s is outside (0, {1}]")]
    BadDuration(f64, f64),
    #[error("an enrollment of {0:?} is already running")]
    Busy(String),
    #[error("{count} faces in view of the {} camera: enrollment needs exactly one", camera.label())]
    SeveralFaces { camera: Camera, count: usize },
    #[error("no face was seen")]
    NoFace,
    #[error("only {got} samples of the face, {needed} needed")]
    TooFewSamples { got: usize, needed: usize },
    #[error("the samples disagree (distance {0:.3} between two of them): more than one person in view?")]
    Inconsistent(f32),
    #[error("this face is already enrolled as {0:?}")]
    AlreadyEnrolledAs(String),
    #[error("cancelled")]
    Cancelled,
    #[error("the gallery refused the samples: {0}")]
    Gallery(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// Every frame: its faces (possibly none).
    Faces {
        camera: Camera,
        stamp: RosTime,
        width: u32,
        height: u32,
        faces: Vec<FaceReport>,
    },
    /// An enrolled person is in view (confirmed track), once per frame that shows them; or, as
    /// [`GUEST`], a confirmed face that matches no one (at most one guest per frame), with a
    /// confidence that grows with its distance past the threshold (at least 0.5).
    PersonSeen {
        camera: Camera,
        stamp: RosTime,
        id: String,
        confidence: f32,
        track: u64,
    },
    TrackLost {
        camera: Camera,
        track: u64,
        id: Option<String>,
    },
    EnrollStarted {
        id: String,
        until: WallTime,
    },
    EnrollProgress {
        id: String,
        samples: usize,
    },
    EnrollDone {
        id: String,
        samples: usize,
        total: usize,
    },
    EnrollRefused {
        id: String,
        reason: EnrollRefusal,
    },
    Forgotten {
        id: String,
        existed: bool,
    },
    /// The gallery changed (enroll or forget): save it.
    GalleryChanged,
    FrameRefused {
        camera: Camera,
        stamp: RosTime,
        reason: FrameRefusal,
    },
    EncodeFailed {
        camera: Camera,
        track: u64,
        error: EncodeError,
    },
}
