//! Enrollment: the embeddings of the single face in view, collected for the requested duration
//! (one every `sample_interval`), checked (enough of them, consistent, nobody else's) and added
//! to the gallery.

use image::RgbImage;

use miro_rl_core::engagement::validate_person_id;
use miro_rl_core::time::WallTime;

use super::{Camera, EnrollRefusal, Event, Vision};
use crate::face::{Detection, Embedding, EncodeError, FaceDetect, FaceEncoder};

/// An enrollment in progress.
#[derive(Debug, Clone)]
pub(super) struct Enrollment {
    pub(super) id: String,
    pub(super) until: WallTime,
    samples: Vec<Embedding>,
    last_sample: Option<WallTime>,
}

impl<E: FaceEncoder, D: FaceDetect> Vision<E, D> {
    pub(super) fn start_enroll(&mut self, id: String, duration: f64, now: WallTime, out: &mut Vec<Event>) {
        let refusal = if let Err(e) = validate_person_id(&id) {
            Some(EnrollRefusal::BadId(e.to_string()))
        } else if !(duration.is_finite() && duration > 0.0 && duration <= self.cfg.enroll.max_duration) {
            Some(EnrollRefusal::BadDuration(duration, self.cfg.enroll.max_duration))
        } else {
            self.enrolling.as_ref().map(|e| EnrollRefusal::Busy(e.id.clone()))
        };
        match refusal {
            Some(reason) => out.push(Event::EnrollRefused { id, reason }),
            None => {
                let until = now + duration;
                self.enrolling = Some(Enrollment { id: id.clone(), until, samples: Vec::new(), last_sample: None });
                out.push(Event::EnrollStarted { id, until });
            }
        }
    }

    /// While enrolling: the embedding of the single face in this frame when a sample is due (the
    /// enrollment is refused when several faces are in view; a failed encoding is reported).
    pub(super) fn enroll_sample(
        &mut self,
        camera: Camera,
        image: &RgbImage,
        detections: &[Detection],
        tracks: &[u64],
        now: WallTime,
        out: &mut Vec<Event>,
    ) -> Option<Embedding> {
        let e = self.enrolling.as_ref()?;
        if detections.len() > 1 {
            let e = self.enrolling.take().expect("enrolling");
            let reason = EnrollRefusal::SeveralFaces { camera, count: detections.len() };
            out.push(Event::EnrollRefused { id: e.id, reason });
            return None;
        }
        let due = e.samples.len() < self.cfg.enroll.max_samples
            && e.last_sample.is_none_or(|t| now - t >= self.cfg.enroll.sample_interval);
        if detections.len() != 1 || !due {
            return None;
        }
        let track = tracks[0];
        match self.encoder.encode(image, &detections[0].bbox) {
            Ok(emb) if emb.dims() == self.model.dims && emb.is_finite() => Some(emb),
            Ok(emb) => {
                let error = if emb.is_finite() {
                    EncodeError::WrongSize { got: emb.dims(), expected: self.model.dims }
                } else {
                    EncodeError::NotFinite
                };
                out.push(Event::EncodeFailed { camera, track, error });
                None
            }
            Err(error) => {
                out.push(Event::EncodeFailed { camera, track, error });
                None
            }
        }
    }

    /// Adds a sample taken at `now`; the enrollment ends once it has `max_samples`.
    pub(super) fn add_sample(&mut self, emb: Embedding, now: WallTime, out: &mut Vec<Event>) {
        let Some(e) = &mut self.enrolling else { return };
        e.samples.push(emb);
        e.last_sample = Some(now);
        out.push(Event::EnrollProgress { id: e.id.clone(), samples: e.samples.len() });
        if e.samples.len() >= self.cfg.enroll.max_samples {
            self.finish_enroll(out);
        }
    }

    pub(super) fn finish_enroll(&mut self, out: &mut Vec<Event>) {
        let Some(e) = self.enrolling.take() else { return };
        let id = e.id.clone();
        match self.check_samples(&e) {
            Err(reason) => out.push(Event::EnrollRefused { id, reason }),
            Ok(()) => {
                let samples = e.samples.len();
                match self.gallery.enroll(&e.id, e.samples) {
                    Ok(total) => {
                        self.tracker.clear_votes();
                        out.push(Event::EnrollDone { id, samples, total });
                        out.push(Event::GalleryChanged);
                    }
                    Err(err) => out.push(Event::EnrollRefused { id, reason: EnrollRefusal::Gallery(err.to_string()) }),
                }
            }
        }
    }

    fn check_samples(&self, e: &Enrollment) -> Result<(), EnrollRefusal> {
        let needed = self.cfg.enroll.min_samples;
        if e.samples.is_empty() {
            return Err(EnrollRefusal::NoFace);
        }
        if e.samples.len() < needed {
            return Err(EnrollRefusal::TooFewSamples { got: e.samples.len(), needed });
        }
        let worst = e
            .samples
            .iter()
            .flat_map(|a| e.samples.iter().map(move |b| a.distance(b, self.model.metric)))
            .fold(0.0f32, f32::max);
        if worst >= self.gallery.threshold {
            return Err(EnrollRefusal::Inconsistent(worst));
        }
        for s in &e.samples {
            if let Some(other) = self.gallery.identify(s).id {
                if other != e.id {
                    return Err(EnrollRefusal::AlreadyEnrolledAs(other));
                }
            }
        }
        Ok(())
    }
}
