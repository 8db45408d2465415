//! Face tracks: a face seen in successive frames of one camera is one track (association by
//! box overlap, else by centre distance). A track keeps the votes of its recognitions; its
//! identity is the majority, confirmed once that majority has enough votes. The tracker says
//! which tracks need recognising: new and unconfirmed ones, and confirmed ones only now and then.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use miro_rl_core::config::{check_range, ConfigError, Validate};
use miro_rl_core::time::{Clocked, WallTime};

use crate::face::{Detection, FaceBox};
use crate::gallery::Match;
use crate::pipeline::Camera;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// A detection continues a track when their boxes overlap at least this much (IoU) ...
    pub min_iou: f32,
    /// ... or when their centres are closer than this many (track) box widths.
    pub max_centre_distance: f32,
    /// A track not seen for this long (seconds) is lost.
    pub lost_after: f64,
    /// Recognitions that must agree (as the majority) before a track's identity is confirmed.
    pub confirm_votes: usize,
    /// The identity is the majority of at most this many latest votes.
    pub max_votes: usize,
    /// A confirmed track is recognised again after this many seconds.
    pub recheck_after: f64,
    /// An unconfirmed track is recognised at most this often (seconds; 0: every frame).
    pub retry_after: f64,
    /// At most this many recognitions per frame (the rest wait for later frames).
    pub max_recognitions_per_frame: usize,
}

impl Default for TrackConfig {
    fn default() -> Self {
        TrackConfig {
            min_iou: 0.3,
            max_centre_distance: 0.5,
            lost_after: 1.0,
            confirm_votes: 2,
            max_votes: 7,
            recheck_after: 3.0,
            retry_after: 0.0,
            max_recognitions_per_frame: 2,
        }
    }
}

impl Validate for TrackConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "min_iou", self.min_iou as f64, 0.0, 1.0, true)?;
        check_range(p, "max_centre_distance", self.max_centre_distance as f64, 0.0, 10.0, false)?;
        check_range(p, "lost_after", self.lost_after, 0.0, 3600.0, true)?;
        check_range(p, "confirm_votes", self.confirm_votes as f64, 1.0, 100.0, false)?;
        check_range(p, "max_votes", self.max_votes as f64, self.confirm_votes as f64, 1000.0, false)?;
        check_range(p, "recheck_after", self.recheck_after, 0.0, 3600.0, false)?;
        check_range(p, "retry_after", self.retry_after, 0.0, 3600.0, false)?;
        check_range(p, "max_recognitions_per_frame", self.max_recognitions_per_frame as f64, 1.0, 100.0, false)?;
        Ok(())
    }
}

/// One recognition of a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Vote {
    pub id: Option<String>,
    pub distance: f32,
    pub confidence: f32,
}

impl From<&Match> for Vote {
    fn from(m: &Match) -> Self {
        Vote { id: m.id.clone(), distance: m.distance, confidence: m.confidence() }
    }
}

/// The smoothed identity of a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Identity {
    /// The person, or `None` for a guest.
    pub id: Option<String>,
    /// Votes for it / all votes kept.
    pub share: f32,
    pub votes: usize,
    /// Mean confidence of the votes for it, times `share`.
    pub confidence: f32,
    /// Mean distance of the votes for it.
    pub distance: f32,
    pub confirmed: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub id: u64,
    pub camera: Camera,
    pub bbox: FaceBox,
    pub score: f64,
    pub first_seen: WallTime,
    pub last_seen: WallTime,
    /// When it was last recognised.
    pub last_recognised: Option<WallTime>,
    pub votes: VecDeque<Vote>,
}

impl Track {
    /// The majority of the votes (ties go to the latest vote's label); None before any vote.
    pub fn identity(&self, confirm_votes: usize) -> Option<Identity> {
        let last = self.votes.back()?;
        let mut best: Option<(&Option<String>, usize)> = None;
        for v in &self.votes {
            let n = self.votes.iter().filter(|w| w.id == v.id).count();
            let better = match best {
                None => true,
                Some((b, bn)) => n > bn || (n == bn && v.id == last.id && *b != last.id),
            };
            if better {
                best = Some((&v.id, n));
            }
        }
        let (id, n) = best?;
        let mine: Vec<&Vote> = self.votes.iter().filter(|v| &v.id == id).collect();
        let share = n as f32 / self.votes.len() as f32;
        let conf = mine.iter().map(|v| v.confidence).sum::<f32>() / n as f32;
        let dist = mine.iter().map(|v| v.distance).sum::<f32>() / n as f32;
        Some(Identity {
            id: id.clone(),
            share,
            votes: n,
            confidence: conf * share,
            distance: dist,
            confirmed: n >= confirm_votes && share > 0.5,
        })
    }

    /// Whether this track should be recognised at `now`, and how urgently (lower first).
    fn recognition_priority(&self, now: WallTime, cfg: &TrackConfig) -> Option<(u8, WallTime)> {
        let Some(last) = self.last_recognised else { return Some((0, self.first_seen)) };
        let confirmed = self.identity(cfg.confirm_votes).is_some_and(|i| i.confirmed);
        if !confirmed {
            (now - last >= cfg.retry_after).then_some((1, last))
        } else {
            (now - last >= cfg.recheck_after).then_some((2, last))
        }
    }
}

/// The tracks of all cameras.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    pub cfg: TrackConfig,
    tracks: Vec<Track>,
    next_id: u64,
}

impl Tracker {
    pub fn new(cfg: TrackConfig) -> Self {
        Tracker { cfg, tracks: Vec::new(), next_id: 1 }
    }

    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    pub fn track(&self, id: u64) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }

    /// Associates one camera's detections of a frame with its tracks (greedy, best overlap
    /// first; one detection per track) and starts new tracks for the rest. Returns the track id
    /// of each detection, in order.
    pub fn update(&mut self, camera: Camera, detections: &[Detection], now: WallTime) -> Vec<u64> {
        let mut pairs: Vec<(f32, usize, usize)> = Vec::new(); // (cost, track index, detection index)
        for (ti, t) in self.tracks.iter().enumerate().filter(|(_, t)| t.camera == camera) {
            for (di, d) in detections.iter().enumerate() {
                let iou = t.bbox.iou(&d.bbox);
                let (tx, ty) = t.bbox.centre();
                let (dx, dy) = d.bbox.centre();
                let centre = ((tx - dx).powi(2) + (ty - dy).powi(2)).sqrt() / t.bbox.w.max(1.0);
                if iou >= self.cfg.min_iou {
                    pairs.push((1.0 - iou, ti, di));
                } else if centre <= self.cfg.max_centre_distance {
                    pairs.push((1.0 + centre, ti, di));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut track_of: Vec<Option<u64>> = vec![None; detections.len()];
        let mut used = vec![false; self.tracks.len()];
        for (_, ti, di) in pairs {
            if used[ti] || track_of[di].is_some() {
                continue;
            }
            used[ti] = true;
            let t = &mut self.tracks[ti];
            t.bbox = detections[di].bbox;
            t.score = detections[di].score;
            t.last_seen = now;
            track_of[di] = Some(t.id);
        }
        track_of
            .into_iter()
            .zip(detections)
            .map(|(id, d)| {
                id.unwrap_or_else(|| {
                    let id = self.next_id;
                    self.next_id += 1;
                    self.tracks.push(Track {
                        id,
                        camera,
                        bbox: d.bbox,
                        score: d.score,
                        first_seen: now,
                        last_seen: now,
                        last_recognised: None,
                        votes: VecDeque::new(),
                    });
                    id
                })
            })
            .collect()
    }

    /// Of `ids` (tracks seen in this frame), those to recognise now, most urgent first, at most
    /// `max_recognitions_per_frame`.
    pub fn due_for_recognition(&self, ids: &[u64], now: WallTime) -> Vec<u64> {
        let mut due: Vec<((u8, WallTime), u64)> = ids
            .iter()
            .filter_map(|&id| self.track(id).and_then(|t| t.recognition_priority(now, &self.cfg)).map(|p| (p, id)))
            .collect();
        due.sort_by(|a, b| a.0 .0.cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1)));
        due.dedup_by_key(|d| d.1);
        due.into_iter().take(self.cfg.max_recognitions_per_frame).map(|d| d.1).collect()
    }

    /// Records a recognition of track `id`.
    pub fn vote(&mut self, id: u64, vote: Vote, now: WallTime) {
        let max = self.cfg.max_votes;
        if let Some(t) = self.tracks.iter_mut().find(|t| t.id == id) {
            t.votes.push_back(vote);
            while t.votes.len() > max {
                t.votes.pop_front();
            }
            t.last_recognised = Some(now);
        }
    }

    /// Marks a track as recognised at `now` without a vote (its recognition failed), so it is
    /// retried on the unconfirmed schedule.
    pub fn attempted(&mut self, id: u64, now: WallTime) {
        if let Some(t) = self.tracks.iter_mut().find(|t| t.id == id) {
            t.last_recognised = Some(now);
        }
    }

    pub fn identity(&self, id: u64) -> Option<Identity> {
        self.track(id).and_then(|t| t.identity(self.cfg.confirm_votes))
    }

    /// Removes and returns the tracks not seen for `lost_after`.
    pub fn expire(&mut self, now: WallTime) -> Vec<Track> {
        let lost_after = self.cfg.lost_after;
        let (lost, kept): (Vec<Track>, Vec<Track>) =
            self.tracks.drain(..).partition(|t| now - t.last_seen >= lost_after);
        self.tracks = kept;
        lost
    }

    /// When the next track would be lost, if any.
    pub fn deadline(&self) -> Option<WallTime> {
        self.tracks.iter().map(|t| t.last_seen + self.cfg.lost_after).min_by(WallTime::total_cmp)
    }

    /// Forgets every track's votes (the gallery changed: identities must be recomputed).
    pub fn clear_votes(&mut self) {
        for t in &mut self.tracks {
            t.votes.clear();
            t.last_recognised = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn w(t: f64) -> WallTime {
        WallTime::from_secs(t)
    }

    fn det(x: f32, y: f32, w: f32) -> Detection {
        Detection { bbox: FaceBox::new(x, y, w, w), score: 5.0 }
    }

    fn vote(id: Option<&str>) -> Vote {
        Vote { id: id.map(String::from), distance: 0.3, confidence: 0.75 }
    }

    #[test]
    fn a_moving_face_stays_one_track() {
        let mut t = Tracker::new(TrackConfig::default());
        let a = t.update(Camera::Left, &[det(100.0, 100.0, 50.0)], w(0.0));
        let b = t.update(Camera::Left, &[det(110.0, 104.0, 52.0)], w(0.1));
        assert_eq!(a, b);
        // Other camera: its own track.
        let c = t.update(Camera::Right, &[det(110.0, 104.0, 52.0)], w(0.1));
        assert_ne!(a, c);
        // A second face appears: new track; the first keeps its id.
        let d = t.update(Camera::Left, &[det(400.0, 100.0, 50.0), det(115.0, 104.0, 52.0)], w(0.2));
        assert_eq!(d[1], a[0]);
        assert_ne!(d[0], a[0]);
        assert_eq!(t.tracks().len(), 3);
    }

    #[test]
    fn tracks_are_lost_after_the_timeout() {
        let mut t = Tracker::new(TrackConfig { lost_after: 1.0, ..Default::default() });
        let a = t.update(Camera::Left, &[det(100.0, 100.0, 50.0)], w(0.0));
        assert_eq!(t.deadline(), Some(w(1.0)));
        assert!(t.expire(w(0.9)).is_empty());
        let lost = t.expire(w(1.0));
        assert_eq!(lost.len(), 1);
        assert_eq!(lost[0].id, a[0]);
        // The same place later is a new track.
        let b = t.update(Camera::Left, &[det(100.0, 100.0, 50.0)], w(1.1));
        assert_ne!(a, b);
    }

    #[test]
    fn majority_smooths_identity() {
        let cfg = TrackConfig { confirm_votes: 2, max_votes: 5, ..Default::default() };
        let mut t = Tracker::new(cfg);
        let id = t.update(Camera::Left, &[det(0.0, 0.0, 50.0)], w(0.0))[0];
        assert_eq!(t.identity(id), None);
        t.vote(id, vote(Some("alice")), w(0.0));
        let i = t.identity(id).unwrap();
        assert_eq!((i.id.as_deref(), i.confirmed), (Some("alice"), false));
        t.vote(id, vote(Some("alice")), w(0.1));
        assert!(t.identity(id).unwrap().confirmed);
        // One stray vote does not flip it.
        t.vote(id, vote(None), w(0.2));
        let i = t.identity(id).unwrap();
        assert_eq!(i.id.as_deref(), Some("alice"));
        assert!((i.share - 2.0 / 3.0).abs() < 1e-6);
        // A consistent change does (old votes fall out of the window).
        for k in 0..4 {
            t.vote(id, vote(Some("bob")), w(1.0 + k as f64));
        }
        assert_eq!(t.identity(id).unwrap().id.as_deref(), Some("bob"));
        assert_eq!(t.track(id).unwrap().votes.len(), 5);
    }

    #[test]
    fn recognition_schedule() {
        let cfg =
            TrackConfig { recheck_after: 3.0, retry_after: 0.0, max_recognitions_per_frame: 1, ..Default::default() };
        let mut t = Tracker::new(cfg);
        let ids = t.update(Camera::Left, &[det(0.0, 0.0, 50.0), det(300.0, 0.0, 50.0)], w(0.0));
        // Budget of one: the older new track first, the other on the next frame.
        let due = t.due_for_recognition(&ids, w(0.0));
        assert_eq!(due, vec![ids[0]]);
        t.vote(ids[0], vote(Some("alice")), w(0.0));
        assert_eq!(t.due_for_recognition(&ids, w(0.1)), vec![ids[1]]);
        t.vote(ids[1], vote(None), w(0.1));
        t.vote(ids[0], vote(Some("alice")), w(0.2));
        t.vote(ids[1], vote(None), w(0.3));
        // Both confirmed: nothing due until recheck_after.
        assert!(t.due_for_recognition(&ids, w(1.0)).is_empty());
        assert_eq!(t.due_for_recognition(&ids, w(3.2)), vec![ids[0]]);
    }

    #[test]
    fn config_validates() {
        assert!(TrackConfig::default().validate("tracks").is_ok());
        let bad = TrackConfig { confirm_votes: 5, max_votes: 3, ..Default::default() };
        assert_eq!(bad.validate("tracks").unwrap_err().key, "tracks.max_votes");
        let bad = TrackConfig { lost_after: f64::NAN, ..Default::default() };
        assert!(bad.validate("").is_err());
    }
}
