//! Fault schedules as users write them, and their resolution against a platform.
//!
//! A schedule is a list of faults separated by `;`:
//!
//! - `device NAME @ TIME`: the device (`ws/gtx580`) is lost at TIME: its running job, its
//!   partial framebuffer, its planned work, and its memory when no other device computes on
//!   it (a GPU's own memory); `fastest-gpu` names the platform's fastest GPU;
//! - `node NAME @ TIME`: the node (`a3`, the first part of its devices' names) is lost with
//!   all its devices, memories (its disk's copies too) and links; the client's node cannot be;
//! - `slow FROM->TO xFACTOR @ TIME..TIME`: the channel from memory FROM to memory TO
//!   (`a0/main->a1/main`, `ws/disk->ws/main`) moves at its bandwidth over FACTOR (above 1 for
//!   a slowdown) from the first TIME until the second; a hop takes the bandwidth of its start.
//!
//! A TIME is seconds of simulated time (`0.02s`, `20ms`) or a share of the fault-free frame
//! (`50%`), for which the run is first simulated without faults.

use engine::{Fault, FaultPlan};
use schedulers::platform::PlatformInstance;
use schedulers::{SimTime, limits};
use serde::{Deserialize, Serialize};

use crate::error::HarnessError;

/// When a fault happens.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum When {
    /// Seconds of simulated time.
    Seconds(f64),
    /// A share of the fault-free frame time, in [0, 1].
    Share(f64),
}

/// What a fault does, by the platform's names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum FaultTarget {
    /// A device lost.
    Device(String),
    /// A node lost.
    Node(String),
    /// A channel slowed by a factor until a time.
    Slow {
        /// Source memory.
        from: String,
        /// Destination memory.
        to: String,
        /// Bandwidth divisor.
        factor: f64,
        /// Until when.
        until: When,
    },
}

/// One fault of a schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultSpec {
    /// What happens.
    pub target: FaultTarget,
    /// When (a slowdown's start).
    pub at: When,
}

/// A fault schedule as written, and its faults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultSchedule {
    /// The text it was parsed from.
    pub text: String,
    /// Its faults, in order.
    pub faults: Vec<FaultSpec>,
}

fn bad(message: String) -> HarnessError {
    HarnessError::Argument {
        name: "faults".into(),
        message,
    }
}

impl FaultSchedule {
    /// Parses a schedule (see the module's documentation); an empty one has no fault.
    pub fn parse(text: &str) -> Result<Self, HarnessError> {
        let mut faults = Vec::new();
        for (i, item) in text.split(';').enumerate() {
            let item = item.trim();
            if item.is_empty() {
                continue;
            }
            let fault =
                parse_fault(item).map_err(|m| bad(format!("fault {} (`{item}`): {m}", i + 1)))?;
            faults.push(fault);
        }
        Ok(Self {
            text: text.trim().to_owned(),
            faults,
        })
    }

    /// Returns true when a time is a share of the fault-free frame: the run needs that frame.
    pub fn needs_fault_free_frame(&self) -> bool {
        self.faults.iter().any(|f| {
            matches!(f.at, When::Share(_))
                || matches!(
                    f.target,
                    FaultTarget::Slow {
                        until: When::Share(_),
                        ..
                    }
                )
        })
    }

    /// Returns the first fault's time as a share of a fault-free frame of `fault_free_s`: as
    /// written when it is one; a time in seconds is taken `time_scale` times (a similar
    /// frame's clock, [`crate::scale::similar`]).
    pub fn first_at_share(&self, fault_free_s: Option<f64>, time_scale: f64) -> Option<f64> {
        match self.faults.first()?.at {
            When::Share(share) => Some(share),
            When::Seconds(s) => fault_free_s.map(|f| s * time_scale / f.max(1e-12)),
        }
    }

    /// Returns the schedule's fault plan on `platform`, shares of the frame taken of
    /// `fault_free_s`, times in seconds taken `time_scale` times (1 but for a similar frame,
    /// whose platform's fixed costs are scaled alike). A name the platform does not have is
    /// an error that lists those it has.
    pub fn resolve(
        &self,
        platform: &PlatformInstance,
        fault_free_s: Option<f64>,
        time_scale: f64,
    ) -> Result<FaultPlan, HarnessError> {
        let dcg = &platform.dcg;
        let time = |when: When| match (when, fault_free_s) {
            (When::Seconds(s), _) => Ok(SimTime::from_secs(s * time_scale)),
            (When::Share(share), Some(frame)) => Ok(SimTime::from_secs(share * frame)),
            (When::Share(_), None) => {
                Err(bad("a share of the frame needs its fault-free time".into()))
            }
        };
        let mut faults = Vec::new();
        for spec in &self.faults {
            let at = time(spec.at)?;
            faults.push(match &spec.target {
                FaultTarget::Device(name) if name == FASTEST_GPU => Fault::Device {
                    device: fastest_gpu(platform, time_scale)
                        .and_then(|n| dcg.devices.iter().find(|d| d.name == n))
                        .map(|d| d.id)
                        .ok_or_else(|| bad(format!("{} has no GPU", platform.platform)))?,
                    at,
                },
                FaultTarget::Device(name) => Fault::Device {
                    device: dcg
                        .devices
                        .iter()
                        .find(|d| &d.name == name)
                        .map(|d| d.id)
                        .ok_or_else(|| {
                            let names: Vec<&str> =
                                dcg.devices.iter().map(|d| d.name.as_str()).collect();
                            bad(format!(
                                "no device `{name}` on {} (devices: {})",
                                platform.platform,
                                names.join(", ")
                            ))
                        })?,
                    at,
                },
                FaultTarget::Node(name) => {
                    let nodes: Vec<(u32, String)> = node_names(platform);
                    let node = nodes.iter().find(|(_, n)| n == name).ok_or_else(|| {
                        let names: Vec<&str> = nodes.iter().map(|(_, n)| n.as_str()).collect();
                        bad(format!(
                            "no node `{name}` on {} (nodes: {})",
                            platform.platform,
                            names.join(", ")
                        ))
                    })?;
                    Fault::Node { node: node.0, at }
                }
                FaultTarget::Slow {
                    from,
                    to,
                    factor,
                    until,
                } => {
                    let channel = dcg
                        .channels
                        .iter()
                        .find(|c| &dcg.memory(c.from).name == from && &dcg.memory(c.to).name == to)
                        .map(|c| c.id)
                        .ok_or_else(|| {
                            bad(format!(
                                "no channel `{from}->{to}` on {} (channels: {})",
                                platform.platform,
                                channel_names(platform).join(", ")
                            ))
                        })?;
                    let until = time(*until)?;
                    if until <= at {
                        return Err(bad(format!(
                            "the slowdown of `{from}->{to}` ends before it starts"
                        )));
                    }
                    Fault::Slow {
                        channel,
                        factor: *factor,
                        from: at,
                        until,
                    }
                }
            });
        }
        FaultPlan::new(platform, &faults).map_err(|e| bad(e.to_string()))
    }
}

/// The device name that stands for the platform's fastest GPU ([`fastest_gpu`]).
pub const FASTEST_GPU: &str = "fastest-gpu";

/// Returns the name of the platform's fastest GPU: the one that takes least time for a job of
/// a thousand rays visiting fifty thousand BVH nodes and testing ten thousand triangles, its
/// setup taken as the frame's (a similar frame's platform, whose setups are `time_scale`
/// times its frame's, ranks as that frame's does).
pub fn fastest_gpu(platform: &PlatformInstance, time_scale: f64) -> Option<String> {
    let dcg = &platform.dcg;
    dcg.devices
        .iter()
        .filter(|d| d.kind == schedulers::dcg::DeviceKind::Gpu)
        .map(|d| {
            let cost = platform.costs[d.id.0 as usize];
            // A similar frame's setup is scaled: the ranking is the large frame's.
            let large = schedulers::platform::catalog::KernelCost {
                setup_s: cost.setup_s / time_scale,
                ..cost
            };
            (large.duration(1_000, 50_000, 10_000), d)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, d)| d.name.clone())
}

/// Returns the platform's nodes by id and name.
fn node_names(platform: &PlatformInstance) -> Vec<(u32, String)> {
    let nodes: std::collections::BTreeSet<u32> =
        platform.dcg.memories.iter().map(|m| m.node).collect();
    nodes
        .into_iter()
        .filter_map(|n| engine::node_name(platform, n).map(|name| (n, name)))
        .collect()
}

/// Returns the platform's channels as `FROM->TO`.
fn channel_names(platform: &PlatformInstance) -> Vec<String> {
    let dcg = &platform.dcg;
    dcg.channels
        .iter()
        .map(|c| format!("{}->{}", dcg.memory(c.from).name, dcg.memory(c.to).name))
        .collect()
}

/// What the largest slowdown is.
const SLOWDOWN: &str = "the largest slowdown (a nanosecond's hop so slowed is the longest step a \
                        run models)";

/// Parses one fault.
fn parse_fault(item: &str) -> Result<FaultSpec, String> {
    let (what, when) = item
        .split_once('@')
        .ok_or("a fault is `WHAT @ TIME`: no `@`")?;
    let mut words = what.split_whitespace();
    let kind = words.next().ok_or("nothing before `@`")?;
    let rest: Vec<&str> = words.collect();
    let one = |rest: &[&str]| match rest {
        [name] => Ok((*name).to_owned()),
        _ => Err(format!("`{kind}` takes one name, not {}", rest.len())),
    };
    match kind {
        "device" => Ok(FaultSpec {
            target: FaultTarget::Device(one(&rest)?),
            at: parse_when(when.trim())?,
        }),
        "node" => Ok(FaultSpec {
            target: FaultTarget::Node(one(&rest)?),
            at: parse_when(when.trim())?,
        }),
        "slow" => {
            let [channel, factor] = rest[..] else {
                return Err("a slowdown is `slow FROM->TO xFACTOR @ TIME..TIME`".into());
            };
            let (from, to) = channel
                .split_once("->")
                .filter(|(f, t)| !f.is_empty() && !t.is_empty())
                .ok_or_else(|| format!("`{channel}` is not a channel `FROM->TO`"))?;
            let factor: f64 = factor
                .strip_prefix('x')
                .and_then(|f| f.parse().ok())
                .filter(|f: &f64| f.is_finite() && *f > 0.0)
                .ok_or_else(|| format!("`{factor}` is not a factor `xN` with N above 0"))?;
            if let Some(why) = limits::positive_within(factor, limits::MAX_SCALE, SLOWDOWN) {
                return Err(format!("`x{factor:e}`: {why}"));
            }
            let (start, end) = when
                .split_once("..")
                .ok_or("a slowdown's time is an interval `TIME..TIME`")?;
            let (at, until) = (parse_when(start.trim())?, parse_when(end.trim())?);
            Ok(FaultSpec {
                target: FaultTarget::Slow {
                    from: from.to_owned(),
                    to: to.to_owned(),
                    factor,
                    until,
                },
                at,
            })
        }
        other => Err(format!("`{other}` is not a fault (device, node or slow)")),
    }
}

/// Parses a time: `0.02s`, `20ms` or `50%`.
fn parse_when(text: &str) -> Result<When, String> {
    let number = |n: &str| {
        n.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| format!("`{text}` is not a time (`0.02s`, `20ms` or `50%`)"))
    };
    let seconds = |s: f64| {
        if s > limits::MAX_CLOCK_S {
            Err(format!(
                "`{text}` is past the clock's last instant ({:e} s)",
                limits::MAX_CLOCK_S
            ))
        } else {
            Ok(When::Seconds(s))
        }
    };
    if let Some(share) = text.strip_suffix('%') {
        let share = number(share)?;
        if share > 100.0 {
            return Err(format!("`{text}` is past the frame's end (at most 100%)"));
        }
        Ok(When::Share(share / 100.0))
    } else if let Some(ms) = text.strip_suffix("ms") {
        seconds(number(ms)? / 1e3)
    } else if let Some(s) = text.strip_suffix('s') {
        seconds(number(s)?)
    } else {
        Err(format!(
            "`{text}` is not a time: it needs a unit (`0.02s`, `20ms` or `50%`)"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_parse_and_name_what_is_wrong() {
        let s = FaultSchedule::parse(
            "device ws/gtx580 @ 50%; node a3@0.02s ; slow a0/main->a1/main x4 @ 10ms..60%",
        )
        .unwrap();
        assert_eq!(s.faults.len(), 3);
        assert_eq!(s.faults[0].at, When::Share(0.5));
        assert_eq!(s.faults[1].target, FaultTarget::Node("a3".into()));
        assert_eq!(s.faults[2].at, When::Seconds(0.01));
        assert!(s.needs_fault_free_frame());
        assert!(FaultSchedule::parse("").unwrap().faults.is_empty());
        for (text, says) in [
            ("device gpu", "no `@`"),
            ("device @ 1s", "one name"),
            ("device a b @ 1s", "one name"),
            ("gpu x @ 1s", "not a fault"),
            ("device x @ 1", "needs a unit"),
            ("device x @ -1s", "not a time"),
            ("device x @ 150%", "past the frame"),
            ("device x @ NaNs", "not a time"),
            ("slow a->b x0 @ 1s..2s", "factor"),
            ("slow ab x2 @ 1s..2s", "not a channel"),
            ("slow a->b x2 @ 1s", "interval"),
            ("slow a->b x1e18 @ 0s..1s", "the largest slowdown"),
            ("device x @ 1e300s", "past the clock"),
        ] {
            let error = FaultSchedule::parse(text).unwrap_err().to_string();
            assert!(error.contains(says), "{text}: {error}");
            assert!(error.contains("fault 1"), "{text}: {error}");
        }
    }
}
