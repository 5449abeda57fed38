//! One case for several configurations at once: while every controller idles, the world does
//! not depend on the configuration, so it runs once; each configuration branches off at the
//! first slot in which its controller has something to do and runs on alone from there.
//!
//! Exact by construction. Before a configuration branches, its controller would have been
//! skipped in every slot (`Controller::would_idle`: no object delivered, a usable ego state,
//! both stages idle), so its brake only ever received the idle request, which is the released
//! brake the shared world coasts with. At the branch the configuration takes the shared world,
//! brake and slot count, and the reports of its own sources over the delay line, and carries
//! on exactly as a run of its own would from that slot (`tests/tests/reproduce.rs` checks
//! every case against the slot-by-slot run).

use crate::run::case::{CaseRun, NoObserver, Outcome};
use crate::run::error::HarnessError;
use crate::run::harness::Harness;
use crate::run::inputs::{ego_state, sensor_message, v2x_message};
use crate::run::timing::Histogram;
use crate::world::scenarios::Case;
use crate::world::sensors::Sensor;
use controller::io::{Inputs, SensorObject, V2xObject};
use controller::time::Instant;
use controller::Controller;

/// What the shared world saw in one slot: the V2X message and one per distinct onboard set.
#[derive(Clone, Debug, Default)]
struct Sighting {
    v2x: Option<V2xObject<f32>>,
    onboard: Vec<Option<SensorObject<f32>>>,
}

/// The configurations of one batch as the shared run needs them.
pub(crate) struct Shared<'h> {
    harnesses: &'h [Harness],
    /// The distinct onboard sensors, and each configuration's index into them.
    sensors: Vec<Sensor>,
    sensor_of: Vec<usize>,
    /// A controller that has never run: it tells whether a slot's ego state lets any
    /// configuration's idle controller be skipped (that check does not use the parameters).
    probe: Controller<f32>,
}

impl<'h> Shared<'h> {
    /// For `harnesses`, which must come from one world configuration and connect directly.
    pub(crate) fn new(harnesses: &'h [Harness]) -> Option<Shared<'h>> {
        let first = harnesses.first()?;
        let mut sensors: Vec<Sensor> = Vec::new();
        let mut sensor_of = Vec::with_capacity(harnesses.len());
        for h in harnesses {
            let i = match sensors.iter().position(|s| s == h.onboard()) {
                Some(i) => i,
                None => {
                    sensors.push(*h.onboard());
                    sensors.len() - 1
                }
            };
            sensor_of.push(i);
        }
        Some(Shared {
            harnesses,
            sensors,
            sensor_of,
            probe: Controller::new(*first.params()),
        })
    }

    /// Runs `case` for every configuration; outcomes in the harnesses' order, each
    /// configuration's steps timed into its histogram (when given).
    pub(crate) fn run(
        &self,
        case: &Case,
        timers: &mut [Option<&mut Histogram>],
    ) -> Result<Vec<Outcome>, HarnessError> {
        let mut coast = Coast::new(self, case);
        let mut outcomes: Vec<Option<Outcome>> = vec![None; self.harnesses.len()];
        let h0 = &self.harnesses[0];
        let dt = h0.cfg().world.slot_s;
        for k in 0..=h0.max_slots() {
            let t = k as f64 * dt;
            if k > 0 && coast.run.advance(t, dt) {
                break;
            }
            coast.sense(self, k);
            let idle_ok = coast.ego_lets_idle(self);
            for (c, h) in self.harnesses.iter().enumerate() {
                if outcomes[c].is_some() || (idle_ok && !coast.delivers(self, c, k)) {
                    continue;
                }
                let timer = timers.get_mut(c).and_then(|t| t.as_deref_mut());
                outcomes[c] = Some(coast.branch(self, h, c, case, k, t, timer)?);
            }
            coast.run.out.steps += 1;
            if outcomes.iter().all(Option::is_some) {
                break;
            }
        }
        let idle_end = coast.run.finish();
        Ok(outcomes
            .into_iter()
            .map(|o| o.unwrap_or(idle_end))
            .collect())
    }
}

/// The shared world of one case: the brake released, no controller stepped, every source's
/// sightings kept over the delay line.
struct Coast<'h> {
    run: CaseRun<'h>,
    ring: Vec<Sighting>,
}

impl<'h> Coast<'h> {
    fn new(shared: &Shared<'h>, case: &'h Case) -> Coast<'h> {
        let h0 = &shared.harnesses[0];
        let run = CaseRun::new(h0, case, true);
        let len = run.reports.len();
        let blank = Sighting {
            v2x: None,
            onboard: vec![None; shared.sensors.len()],
        };
        Coast {
            run,
            ring: vec![blank; len],
        }
    }

    /// What every source sees in slot `k`.
    fn sense(&mut self, shared: &Shared<'_>, k: usize) {
        let h0 = self.run.h;
        let stamp = Instant::from_micros(k as i64 * h0.slot_us());
        let (w, obs, class) = (&self.run.world, &self.run.obstructions, self.run.class);
        let n = self.ring.len();
        let slot = &mut self.ring[k % n];
        slot.v2x = h0
            .v2x()
            .sees(&w.ego, &w.opp, obs)
            .then(|| v2x_message(w, stamp, class));
        for (seen, sensor) in slot.onboard.iter_mut().zip(&shared.sensors) {
            *seen = sensor
                .sees(&w.ego, &w.opp, obs)
                .then(|| sensor_message(w, stamp, class));
        }
    }

    /// Whether the ego state of this slot lets an idle controller with no objects be skipped.
    fn ego_lets_idle(&self, shared: &Shared<'_>) -> bool {
        let inputs = Inputs {
            ego: ego_state(&self.run.world, self.run.act.decel()),
            ..Inputs::default()
        };
        shared.probe.would_idle(&inputs)
    }

    /// Whether configuration `c` is delivered an object in slot `k`.
    fn delivers(&self, shared: &Shared<'_>, c: usize, k: usize) -> bool {
        let h = &shared.harnesses[c];
        let n = self.ring.len();
        let v2x =
            h.uses_v2x() && k >= h.v2x_delay() && self.ring[(k - h.v2x_delay()) % n].v2x.is_some();
        let sensor = k >= h.sensor_delay()
            && self.ring[(k - h.sensor_delay()) % n].onboard[shared.sensor_of[c]].is_some();
        v2x || sensor
    }

    /// Configuration `c` takes the shared state in slot `k` and runs the case to its end.
    #[allow(clippy::too_many_arguments)]
    fn branch(
        &self,
        shared: &Shared<'_>,
        h: &'h Harness,
        c: usize,
        case: &'h Case,
        k: usize,
        t: f64,
        mut timer: Option<&mut Histogram>,
    ) -> Result<Outcome, HarnessError> {
        let mut run = CaseRun::new(h, case, true);
        run.world = self.run.world;
        run.act = self.run.act.clone();
        run.out = self.run.out;
        let n = self.ring.len();
        let s = shared.sensor_of[c];
        for j in k.saturating_sub(n - 1)..=k {
            let seen = &self.ring[j % n];
            let v2x = if h.uses_v2x() { seen.v2x } else { None };
            run.reports.record(j, v2x, seen.onboard[s]);
        }
        let now = &self.ring[k % n];
        let seen = (h.uses_v2x() && now.v2x.is_some(), now.onboard[s].is_some());
        let dt = h.cfg().world.slot_s;
        run.decide(k, t, dt, seen, timer.as_deref_mut(), &mut NoObserver)?;
        for j in k + 1..=h.max_slots() {
            let tj = j as f64 * dt;
            if run.advance(tj, dt) {
                break;
            }
            run.slot(j, tj, dt, timer.as_deref_mut(), &mut NoObserver)?;
        }
        Ok(run.finish())
    }
}
