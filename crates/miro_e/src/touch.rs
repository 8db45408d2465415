//! Touch bitmasks to discrete events. At 50 Hz one pat is dozens of messages, so events come
//! from the start of a contact (a rising edge), with a debounce: a release shorter than
//! `debounce` seconds does not end a contact.
//!
//! - Head pat: the start of a head contact, reported at once.
//! - Body contact: classified when it ends. If it ran along one body line (bits 4-8 or 9-13)
//!   over at least `stroke_min_pads` pads in order, within `stroke_max_duration`, it is the
//!   user's **end signal** (a stroke along the back); any other body contact is a **body pat**.

use miro_rl_core::config::{check_range, join, ConfigError, Validate};
use miro_rl_core::engagement::Input;
use miro_rl_core::time::WallTime;
use serde::{Deserialize, Serialize};

use crate::limits::{BODY_LINES, BODY_MASK_DEFAULT, TOUCH_DEFINED_BITS};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TouchConfig {
    /// Seconds a pad group must stay released before a new contact counts.
    pub debounce: f64,
    /// Head pads in use.
    pub head_mask: u16,
    /// Body pads in use (the MDK masks out bits 0-3).
    pub body_mask: u16,
    /// Fewest pads of one line, touched in order, that make a stroke (the end signal).
    pub stroke_min_pads: u8,
    /// Longest a stroke may take, seconds.
    pub stroke_max_duration: f64,
}

impl Default for TouchConfig {
    fn default() -> Self {
        TouchConfig {
            debounce: 0.25,
            head_mask: TOUCH_DEFINED_BITS,
            body_mask: BODY_MASK_DEFAULT,
            stroke_min_pads: 4,
            stroke_max_duration: 2.5,
        }
    }
}

impl Validate for TouchConfig {
    fn validate(&self, p: &str) -> Result<(), ConfigError> {
        check_range(p, "debounce", self.debounce, 0.0, 5.0, false)?;
        check_range(p, "stroke_max_duration", self.stroke_max_duration, 0.0, 60.0, true)?;
        if !(2..=5).contains(&self.stroke_min_pads) {
            return Err(ConfigError::new(
                join(p, "stroke_min_pads"),
                format!("{} is outside [2, 5]", self.stroke_min_pads),
            ));
        }
        for (key, mask) in [("head_mask", self.head_mask), ("body_mask", self.body_mask)] {
            if mask & !TOUCH_DEFINED_BITS != 0 {
                return Err(ConfigError::new(join(p, key), format!("{mask:#06x} uses bits above 13")));
            }
        }
        Ok(())
    }
}

/// A touch gesture. Its snake_case label is the `kind` of a `miro_rl_msgs/TouchEvent`.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    strum::EnumString,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumIter,
)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
pub enum TouchEvent {
    HeadPat,
    BodyPat,
    EndSignal,
}

impl TouchEvent {
    pub fn label(self) -> &'static str {
        self.into()
    }
}

/// What a gesture tells the engagement level.
impl From<TouchEvent> for Input {
    fn from(e: TouchEvent) -> Input {
        match e {
            TouchEvent::HeadPat => Input::HeadPat,
            TouchEvent::BodyPat => Input::BodyPat,
            TouchEvent::EndSignal => Input::EndSignal,
        }
    }
}

/// A bitmask with bits above 13 set: not a MiRo-E touch reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("touch bitmask {0:#06x} sets undefined bits {undefined:#06x}", undefined = .0 & !TOUCH_DEFINED_BITS)]
pub struct UndefinedBits(pub u16);

#[derive(Debug, Clone, Default)]
struct Contact {
    touching: bool,
    started_at: WallTime,
    released_at: Option<WallTime>,
    /// Body pads in the order they were first touched during this contact.
    order: Vec<u8>,
    seen: u16,
}

impl Contact {
    /// Feeds one reading; true when a new contact starts.
    fn feed(&mut self, bits: u16, now: WallTime, debounce: f64) -> bool {
        let mut started = false;
        if bits != 0 {
            if !self.touching {
                let bounced = self.released_at.is_some_and(|r| now - r < debounce);
                if !bounced {
                    self.started_at = now;
                    self.order.clear();
                    self.seen = 0;
                    started = true;
                }
                self.touching = true;
                self.released_at = None;
            }
            let new = bits & !self.seen;
            for b in 0..16u8 {
                if new & (1 << b) != 0 {
                    self.order.push(b);
                }
            }
            self.seen |= bits;
        } else if self.touching {
            self.touching = false;
            self.released_at = Some(now);
        }
        started
    }

    /// True once a contact that started has been released for `debounce`.
    fn ended(&self, now: WallTime, debounce: f64) -> bool {
        !self.touching && self.released_at.is_some_and(|r| now - r >= debounce) && !self.order.is_empty()
    }
}

/// Decodes the head and body touch topics into [`TouchEvent`]s.
#[derive(Debug, Clone)]
pub struct TouchDecoder {
    cfg: TouchConfig,
    head: Contact,
    body: Contact,
}

impl TouchDecoder {
    pub fn new(cfg: TouchConfig) -> Self {
        TouchDecoder { cfg, head: Contact::default(), body: Contact::default() }
    }

    pub fn config(&self) -> &TouchConfig {
        &self.cfg
    }

    pub fn head(&mut self, bits: u16, now: WallTime) -> Result<Option<TouchEvent>, UndefinedBits> {
        check(bits)?;
        let started = self.head.feed(bits & self.cfg.head_mask, now, self.cfg.debounce);
        Ok(started.then_some(TouchEvent::HeadPat))
    }

    pub fn body(&mut self, bits: u16, now: WallTime) -> Result<Option<TouchEvent>, UndefinedBits> {
        check(bits)?;
        let ended = self.poll(now);
        self.body.feed(bits & self.cfg.body_mask, now, self.cfg.debounce);
        Ok(ended)
    }

    /// Classifies a body contact whose release has outlasted the debounce.
    pub fn poll(&mut self, now: WallTime) -> Option<TouchEvent> {
        if !self.body.ended(now, self.cfg.debounce) {
            return None;
        }
        let duration = self.body.released_at.unwrap_or(now) - self.body.started_at;
        let stroke = duration <= self.cfg.stroke_max_duration
            && BODY_LINES.iter().any(|&(lo, hi)| {
                let line: Vec<u8> = self.body.order.iter().copied().filter(|b| (lo..=hi).contains(b)).collect();
                line.len() >= self.cfg.stroke_min_pads as usize
                    && (line.windows(2).all(|w| w[0] < w[1]) || line.windows(2).all(|w| w[0] > w[1]))
            });
        self.body.order.clear();
        Some(if stroke { TouchEvent::EndSignal } else { TouchEvent::BodyPat })
    }
}

fn check(bits: u16) -> Result<(), UndefinedBits> {
    if bits & !TOUCH_DEFINED_BITS != 0 {
        Err(UndefinedBits(bits))
    } else {
        Ok(())
    }
}

/// Bitmask frames (at `rate` Hz) a user produces for a gesture, for the mock robot and tests.
pub mod gesture {
    /// A pat: `pads` held for `seconds`.
    pub fn pat(pads: u16, seconds: f64, rate: f64) -> Vec<u16> {
        vec![pads; (seconds * rate).ceil().max(1.0) as usize]
    }

    /// A stroke along bits `from..=to` (either direction), `seconds` long, one or two pads at a time.
    pub fn stroke(from: u8, to: u8, seconds: f64, rate: f64) -> Vec<u16> {
        let pads: Vec<u8> = if from <= to { (from..=to).collect() } else { (to..=from).rev().collect() };
        let frames = (seconds * rate).ceil().max(pads.len() as f64) as usize;
        (0..frames)
            .map(|i| {
                let k = i * pads.len() / frames;
                let mut bits = 1u16 << pads[k];
                if k + 1 < pads.len() && (i * pads.len()) % frames * 2 > frames {
                    bits |= 1 << pads[k + 1];
                }
                bits
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATE: f64 = 50.0;

    /// Plays frames at 50 Hz from `t0`, then `gap` seconds of zeros; returns events.
    fn play(d: &mut TouchDecoder, head: bool, frames: &[u16], t0: f64, gap: f64) -> Vec<TouchEvent> {
        let mut ev = vec![];
        let mut t = t0;
        let zeros = (gap * RATE) as usize;
        for &f in frames.iter().chain(std::iter::repeat_n(&0, zeros)) {
            let now = WallTime::from_secs(t);
            let e = if head { d.head(f, now) } else { d.body(f, now) }.unwrap();
            ev.extend(e);
            t += 1.0 / RATE;
        }
        ev
    }

    #[test]
    fn one_pat_is_one_event_not_fifty() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        let ev = play(&mut d, true, &gesture::pat(0b110, 1.0, RATE), 0.0, 0.5);
        assert_eq!(ev, vec![TouchEvent::HeadPat]);
    }

    #[test]
    fn a_flickering_contact_is_debounced() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        let frames: Vec<u16> = (0..50).map(|i| if i % 4 == 0 { 0 } else { 1 }).collect();
        assert_eq!(play(&mut d, true, &frames, 0.0, 0.5), vec![TouchEvent::HeadPat]);
        // Two pats with a real gap are two events.
        let mut two = gesture::pat(1, 0.3, RATE);
        two.extend(vec![0; 20]);
        two.extend(gesture::pat(1, 0.3, RATE));
        assert_eq!(play(&mut d, true, &two, 10.0, 0.5).len(), 2);
    }

    #[test]
    fn body_pat_and_back_stroke() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        assert_eq!(play(&mut d, false, &gesture::pat(0b11 << 5, 0.5, RATE), 0.0, 0.5), vec![TouchEvent::BodyPat]);
        assert_eq!(play(&mut d, false, &gesture::stroke(9, 13, 1.0, RATE), 5.0, 0.5), vec![TouchEvent::EndSignal]);
        assert_eq!(play(&mut d, false, &gesture::stroke(8, 4, 1.0, RATE), 9.0, 0.5), vec![TouchEvent::EndSignal]);
        // Too slow is a long pat, not a stroke; too short a stroke is a pat.
        assert_eq!(play(&mut d, false, &gesture::stroke(9, 13, 4.0, RATE), 20.0, 0.5), vec![TouchEvent::BodyPat]);
        assert_eq!(play(&mut d, false, &gesture::stroke(9, 10, 0.5, RATE), 30.0, 0.5), vec![TouchEvent::BodyPat]);
    }

    #[test]
    fn the_self_stroked_central_line_is_masked() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        assert!(play(&mut d, false, &gesture::stroke(0, 3, 1.0, RATE), 0.0, 0.5).is_empty());
    }

    #[test]
    fn undefined_bits_are_refused_and_change_nothing() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        assert_eq!(d.head(0x8001, WallTime::from_secs(0.0)), Err(UndefinedBits(0x8001)));
        assert_eq!(d.body(0x4000, WallTime::from_secs(0.0)), Err(UndefinedBits(0x4000)));
        assert_eq!(d.head(1, WallTime::from_secs(0.1)), Ok(Some(TouchEvent::HeadPat)));
    }

    #[test]
    fn a_1khz_flood_gives_one_event() {
        let mut d = TouchDecoder::new(TouchConfig::default());
        let mut n = 0;
        for i in 0..5000 {
            n += d.head(0x3FFF, WallTime::from_secs(i as f64 / 1000.0)).unwrap().is_some() as u32;
        }
        assert_eq!(n, 1);
    }

    #[test]
    fn config_errors_name_the_key() {
        assert_eq!(TouchConfig::default().validate("touch"), Ok(()));
        let cases = [
            (TouchConfig { debounce: f64::NAN, ..Default::default() }, "touch.debounce"),
            (TouchConfig { debounce: 6.0, ..Default::default() }, "touch.debounce"),
            (TouchConfig { stroke_max_duration: 0.0, ..Default::default() }, "touch.stroke_max_duration"),
            (TouchConfig { stroke_min_pads: 1, ..Default::default() }, "touch.stroke_min_pads"),
            (TouchConfig { body_mask: 0x8000, ..Default::default() }, "touch.body_mask"),
        ];
        for (cfg, key) in cases {
            assert_eq!(cfg.validate("touch").unwrap_err().key, key, "{cfg:?}");
        }
    }

    #[test]
    fn kinds_are_the_message_labels() {
        for (e, kind) in [
            (TouchEvent::HeadPat, "head_pat"),
            (TouchEvent::BodyPat, "body_pat"),
            (TouchEvent::EndSignal, "end_signal"),
        ] {
            assert_eq!(e.label(), kind);
            assert_eq!(kind.parse::<TouchEvent>(), Ok(e));
        }
        assert!("HEAD_PAT".parse::<TouchEvent>().is_err() && "".parse::<TouchEvent>().is_err());
        assert_eq!(Input::from(TouchEvent::EndSignal), Input::EndSignal);
        assert_eq!(UndefinedBits(0xC001).to_string(), "touch bitmask 0xc001 sets undefined bits 0xc000");
    }
}
