//! Timelines of a run: one span per job and per transfer hop, written as Chrome trace-event
//! JSON (which Perfetto opens), one track per device and per medium.

use serde::Serialize;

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
