//! A resolved run held to what the clock and the memories can hold ([`schedulers::limits`]):
//! its blocks' bytes, and every step it models (the largest block's hop over each channel,
//! slowed by the schedule's slowdowns of it; each device's setup), before it runs. The error
//! names the value that makes the step and the limit.

use schedulers::limits::{MAX_BYTES, MAX_STEP_S};
use schedulers::platform::PlatformInstance;

use crate::error::HarnessError;
use crate::faults::{FaultSchedule, FaultTarget};
use crate::scale::Knobs;

fn refuse(name: &str, message: String) -> HarnessError {
    HarnessError::Argument {
        name: name.into(),
        message,
    }
}

/// Checks that the blocks as stored (`stored` bytes), times the block-byte scale, are bytes a
/// memory can count, one by one and all together.
pub fn check_bytes(stored: &[u64], knobs: &Knobs) -> Result<(), HarnessError> {
    let largest = stored.iter().copied().max().unwrap_or(0) as f64 * knobs.block_scale;
    let total = stored.iter().map(|&b| b as f64).sum::<f64>() * knobs.block_scale;
    if largest.max(total) > MAX_BYTES {
        return Err(refuse(
            "block-scale",
            format!(
                "{:e} makes the scene {total:e} bytes (its largest block {largest:e}), past the \
                 {MAX_BYTES:e} bytes (2^64) a memory counts",
                knobs.block_scale
            ),
        ));
    }
    Ok(())
}

/// Checks that no step the run models is longer than [`MAX_STEP_S`]: the largest of
/// `block_bytes` over every channel, at the slowest the schedule's slowdowns make it, and
/// every device's setup (the setup scale already applied to `instance`).
pub fn check_steps(
    instance: &PlatformInstance,
    block_bytes: &[u64],
    knobs: &Knobs,
    faults: Option<&FaultSchedule>,
) -> Result<(), HarnessError> {
    let dcg = &instance.dcg;
    let largest = block_bytes.iter().copied().max().unwrap_or(0);
    let limit = format!("past {MAX_STEP_S:e} s, the longest step a run models");
    for channel in &dcg.channels {
        let (from, to) = (&dcg.memory(channel.from).name, &dcg.memory(channel.to).name);
        let slowest = faults
            .into_iter()
            .flat_map(|s| &s.faults)
            .filter_map(|f| match &f.target {
                FaultTarget::Slow {
                    from: f,
                    to: t,
                    factor,
                    ..
                } if f == from && t == to => Some(*factor),
                _ => None,
            })
            .fold(1.0, f64::max);
        let seconds = channel.transfer_time(largest) * slowest;
        if seconds.is_nan() || seconds > MAX_STEP_S {
            let (name, value) = if slowest > 1.0 {
                (
                    "faults",
                    format!("a slowdown of `{from}->{to}` by x{slowest:e}"),
                )
            } else if knobs.block_scale != 1.0 {
                ("block-scale", format!("{:e}", knobs.block_scale))
            } else {
                ("platform", format!("`{from}->{to}`'s bandwidth"))
            };
            return Err(refuse(
                name,
                format!(
                    "{value} makes the hop of a block of {largest} bytes over `{from}->{to}` \
                     {seconds:e} s, {limit}"
                ),
            ));
        }
    }
    for (device, cost) in dcg.devices.iter().zip(&instance.costs) {
        if cost.setup_s.is_nan() || cost.setup_s > MAX_STEP_S {
            return Err(refuse(
                "setup-scale",
                format!(
                    "{:e} makes a job's setup on `{}` {:e} s, {limit}",
                    knobs.setup_scale, device.name, cost.setup_s
                ),
            ));
        }
    }
    Ok(())
}
