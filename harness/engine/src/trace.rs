//! Timelines of a run: one span per job and per transfer hop, written as Chrome trace-event
//! JSON (which Perfetto opens), one track per device and per medium.

use schedulers::SimTime;
use schedulers::platform::PlatformInstance;
use serde::Serialize;

/// The spans of a run as it goes, when they are kept: one track per device, then per medium.
pub(crate) struct Trace {
    record: bool,
    /// Track names: devices, then media.
    tracks: Vec<String>,
    /// Spans recorded so far.
    spans: Vec<Span>,
}

impl Trace {
    /// Returns the tracks of `platform`; spans are kept when `record` is set.
    pub(crate) fn new(platform: &PlatformInstance, record: bool) -> Self {
        let dcg = &platform.dcg;
        let mut tracks: Vec<String> = dcg.devices.iter().map(|d| d.name.clone()).collect();
        tracks.extend((0..dcg.media).map(|m| medium_name(platform, m)));
        Self {
            record,
            tracks,
            spans: Vec::new(),
        }
    }

    /// Records a span from `now` to `end` on a track (devices, then media), if spans are kept.
    pub(crate) fn span(
        &mut self,
        now: SimTime,
        track: usize,
        name: impl FnOnce() -> String,
        category: &str,
        end: SimTime,
    ) {
        if self.record {
            self.spans.push(Span {
                track: self.tracks[track].clone(),
                name: name(),
                category: category.into(),
                start_s: now.secs(),
                end_s: end.secs(),
            });
        }
    }

    /// Returns the track names and the spans recorded.
    pub(crate) fn finish(self) -> (Vec<String>, Vec<Span>) {
        (self.tracks, self.spans)
    }
}

/// Returns a medium's track name: its channels' endpoints.
fn medium_name(platform: &PlatformInstance, medium: u32) -> String {
    let dcg = &platform.dcg;
    let channels: Vec<String> = dcg
        .channels
        .iter()
        .filter(|c| c.medium.0 == medium)
        .map(|c| format!("{}->{}", dcg.memory(c.from).name, dcg.memory(c.to).name))
        .collect();
    if channels.len() == 1 {
        channels[0].clone()
    } else {
        format!(
            "{} (shared: {})",
            channels[0].split("->").next().unwrap_or("medium"),
            channels.len()
        )
    }
}

/// One span on a track.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Span {
    /// Track: a device's or a medium's name.
    pub track: String,
    /// What ran (`RayIntersect b3`, `block b3`, `rays`, `framebuffer`, `dummy`).
    pub name: String,
    /// Kind, for colouring: `RayIntersect`, `ShadowRayIntersect`, `block`, `rays`, `framebuffer`, `dummy`.
    pub category: String,
    /// Start in seconds.
    pub start_s: f64,
    /// End in seconds.
    pub end_s: f64,
}

#[derive(Serialize)]
struct TraceEvent<'a> {
    name: &'a str,
    cat: &'a str,
    ph: &'static str,
    ts: f64,
    dur: f64,
    pid: u32,
    tid: usize,
}

#[derive(Serialize)]
struct ThreadName<'a> {
    name: &'static str,
    ph: &'static str,
    pid: u32,
    tid: usize,
    args: ThreadNameArgs<'a>,
}

#[derive(Serialize)]
struct ThreadNameArgs<'a> {
    name: &'a str,
}

/// Returns the spans as Chrome trace-event JSON; tracks appear in `tracks` order.
pub fn chrome_trace(tracks: &[String], spans: &[Span]) -> Vec<u8> {
    let tid = |track: &str| {
        tracks
            .iter()
            .position(|t| t == track)
            .unwrap_or(tracks.len())
    };
    let mut events: Vec<serde_json::Value> = tracks
        .iter()
        .enumerate()
        .map(|(i, t)| {
            serde_json::to_value(ThreadName {
                name: "thread_name",
                ph: "M",
                pid: 0,
                tid: i,
                args: ThreadNameArgs { name: t },
            })
            .expect("serialises")
        })
        .collect();
    events.extend(spans.iter().map(|s| {
        serde_json::to_value(TraceEvent {
            name: &s.name,
            cat: &s.category,
            ph: "X",
            ts: s.start_s * 1e6,
            dur: (s.end_s - s.start_s) * 1e6,
            pid: 0,
            tid: tid(&s.track),
        })
        .expect("serialises")
    }));
    serde_json::to_vec(&serde_json::json!({ "traceEvents": events, "displayTimeUnit": "ms" }))
        .expect("serialises")
}
