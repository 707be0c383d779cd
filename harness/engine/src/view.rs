//! The scheduler's view of the engine, built in buffers kept from call to call, and the call
//! itself: the policy's answer is checked against the view it answered before it is applied.

use std::time::Instant;

use schedulers::contract::check_answer;
use schedulers::{Calls, DevicePlan, DeviceState, PendingJob, SchedulerView};

use crate::EngineError;
use crate::backend::Backend;
use crate::engine::Engine;
use crate::jobs::Job;
use crate::projection::Placing;
use crate::workload::Workload;

/// The jobs and devices of the scheduler's view, kept from call to call so that building the
/// next view reuses their room.
#[derive(Debug, Default)]
pub(crate) struct ViewBuffers {
    /// Jobs not assigned to any device.
    pending: Vec<PendingJob>,
    /// Jobs assigned and not started.
    planned: Vec<PendingJob>,
    /// Each device's state.
    devices: Vec<DeviceState>,
}

/// Writes the views of `jobs` over `views`, reusing the room of those there.
fn refill<'j, W: Workload + 'j>(
    views: &mut Vec<PendingJob>,
    jobs: impl Iterator<Item = &'j Job<W>>,
) {
    let mut n = 0;
    for job in jobs {
        match views.get_mut(n) {
            Some(view) => job.view_into(view),
            None => views.push(job.view()),
        }
        n += 1;
    }
    views.truncate(n);
}

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Calls the scheduler and applies its answer; for a planning policy, notes when it asked
    /// to be called again or, if it did not, when each device's planned work is now expected
    /// to end.
    pub(crate) fn call_scheduler(&mut self) -> Result<(), EngineError<W::Error>> {
        let plans = self.view_and_schedule()?;
        self.apply(plans);
        if let Calls::Ahead { .. } = self.calls {
            self.recall = self.scheduler.recall_at();
            if self.recall.is_none() {
                self.plan_ends = self.project(Placing::Everything).devices;
            }
        }
        Ok(())
    }

    /// Returns true when the policy is due a call after this instant's events.
    pub(crate) fn call_due(&self) -> bool {
        let waiting = !self.queues.pending.is_empty();
        let dcg = &self.platform.dcg;
        let idle = self
            .devices
            .iter()
            .zip(&dcg.devices)
            .any(|(d, c)| d.running.is_none() && d.plan.is_empty() && !dcg.device_lost(c.id));
        match self.calls {
            Calls::OnEvents => self.new_jobs || self.fell_idle || (idle && waiting),
            Calls::Ahead { lead_s } => {
                let short =
                    match self.recall {
                        Some(at) => self.now >= at,
                        None => self.plan_ends.iter().zip(&dcg.devices).any(|(&end, c)| {
                            end < self.now.after(lead_s) && !dcg.device_lost(c.id)
                        }),
                    };
                waiting && (idle || short)
            }
        }
    }

    /// Builds the scheduler's view (in the buffers kept from the last call), calls it and
    /// checks its answer against the view; the policy's own wall time is counted, the view's
    /// building is the engine's.
    fn view_and_schedule(&mut self) -> Result<Vec<DevicePlan>, EngineError<W::Error>> {
        let mut views = std::mem::take(&mut self.views);
        refill(&mut views.pending, self.queues.pending.values());
        refill(
            &mut views.planned,
            self.devices
                .iter()
                .flat_map(|d| d.plan.iter().filter(|p| !p.started()).map(|p| &p.job)),
        );
        views
            .devices
            .resize_with(self.devices.len(), DeviceState::default);
        let committed = self.project(Placing::Committed);
        let everything = self.project(Placing::Everything);
        for (((d, state), &busy), &planned) in self
            .devices
            .iter()
            .zip(&mut views.devices)
            .zip(&committed.devices)
            .zip(&everything.devices)
        {
            state.running = d.running.as_ref().map(|r| r.view.clone());
            state.running_until = if d.running.is_some() {
                d.estimated_end.max(self.now)
            } else {
                self.now
            };
            state.busy_until = busy;
            state.planned_until = planned;
            state.planned.clear();
            state.planned.extend(d.plan.iter().map(|p| p.job.id));
        }
        let planned_loads = everything.planned_loads(&self.residency);
        let view = SchedulerView {
            now: self.now,
            dcg: &self.platform.dcg,
            timing: &self.timing,
            residency: &self.residency,
            devices: &views.devices,
            media_busy_until: &committed.media,
            media_planned_until: &everything.media,
            planned_loads: &planned_loads,
            pending: &views.pending,
            planned_jobs: &views.planned,
        };
        let start = Instant::now();
        let plans = self.scheduler.schedule(&view);
        self.metrics.scheduler_wall_s += start.elapsed().as_secs_f64();
        self.metrics.scheduler_calls += 1;
        let checked = check_answer(&view, &plans).map_err(EngineError::Contract);
        self.views = views;
        checked.map(|()| plans)
    }
}
