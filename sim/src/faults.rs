//! The plant's side of a scenario's faults: what they do to the surfaces, to what the controller
//! sees, and to the commands the plant applies. No I/O: the in-process loop and the bus plant
//! call the same [`Injector`] at the same points of a tick, so their runs agree.
//!
//! Order within a tick k at time t:
//! 1. [`Injector::sense`]: the true measurement is recorded; the controller is given, per signal,
//!    its value `ticks` ago (delay) or at the freeze (frozen), plus every active bias, plus noise.
//! 2. The controller answers.
//! 3. [`Injector::command`]: the plant applies the answer of `ticks` ago (delay), or holds the last
//!    applied command when this one is dropped.
//! 4. [`Injector::surfaces`] gives the actuator faults for the integration step from t to t + dt.
//!
//! Seeded faults (noise, drops) draw from their own ChaCha8 stream, seeded by the fault's `seed`,
//! one draw per tick while active: the same scenario gives the same run.

use flight::actuators::{Controls, SurfaceFaults, LEFT, RIGHT, RUDDER};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use simbus_shared::scenario::{Fault, Scenario, Surface};
use simbus_shared::trajectory::command;
use std::collections::VecDeque;

/// Measurement in the order of [`simbus_shared::scenario::Signal::ALL`]: α, β (rad), p, q, r
/// (rad/s), V (ft/s), h (ft).
pub type Signals = [f64; 7];

fn surface_index(surface: Surface) -> usize {
    match surface {
        Surface::LeftStabilizer => LEFT,
        Surface::RightStabilizer => RIGHT,
        Surface::Rudder => RUDDER,
    }
}

/// The indices of the set bits of a fault mask (the faults acting), lowest first. A mask is a
/// plain number, so loops over it may update the injector's state as they go.
fn bits(mask: u32) -> impl Iterator<Item = usize> {
    (0..u32::BITS as usize).filter(move |&i| mask & (1 << i) != 0)
}

/// The plant's fault state over a run.
pub struct Injector {
    faults: Vec<Fault>,
    dt_s: f64,
    /// One generator per seeded fault (by index), advanced only while that fault is active.
    streams: Vec<Option<ChaCha8Rng>>,
    /// True measurements of the last ticks, newest last (as long as the longest sensor delay).
    truth: VecDeque<Signals>,
    /// Frozen faults' held values, by fault index, from their first active tick.
    frozen: Vec<Option<f64>>,
    /// The controller's commands of the last ticks, newest last (as long as the longest delay).
    commands: VecDeque<Controls>,
    last_applied: Option<Controls>,
    sensor_history: usize,
    command_history: usize,
    pub dropped_commands: u64,
    pub delayed_commands: u64,
}

impl Injector {
    pub fn new(s: &Scenario) -> Self {
        let faults = s.faults.clone();
        let streams = faults
            .iter()
            .map(|f| match *f {
                Fault::SensorNoise { seed, .. } | Fault::CommandDrop { seed, .. } => Some(ChaCha8Rng::seed_from_u64(seed)),
                _ => None,
            })
            .collect();
        let longest = |pick: fn(&Fault) -> Option<u32>| faults.iter().filter_map(pick).max().unwrap_or(0) as usize + 1;
        let sensor_history = longest(|f| if let Fault::SensorDelay { ticks, .. } = f { Some(*ticks) } else { None });
        let command_history = longest(|f| if let Fault::CommandDelay { ticks, .. } = f { Some(*ticks) } else { None });
        Self {
            frozen: vec![None; faults.len()],
            faults,
            dt_s: s.dt_s,
            streams,
            truth: VecDeque::with_capacity(sensor_history),
            commands: VecDeque::with_capacity(command_history),
            last_applied: None,
            sensor_history,
            command_history,
            dropped_commands: 0,
            delayed_commands: 0,
        }
    }

    /// Bit i set while `fault[i]` acts.
    pub fn active_mask(&self, t_s: f64) -> u32 {
        self.faults.iter().enumerate().filter(|(_, f)| f.is_active(t_s, self.dt_s)).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// Actuator faults (the paper's Λ among them) for the step from `t_s`.
    pub fn surfaces(&self, t_s: f64) -> SurfaceFaults {
        let mut f = SurfaceFaults::default();
        for i in bits(self.active_mask(t_s)) {
            match self.faults[i] {
                Fault::ChannelEffectiveness { lambda, .. } => {
                    for (c, l) in f.channel_effectiveness.iter_mut().zip(lambda) {
                        *c *= l;
                    }
                }
                Fault::SurfaceEffectiveness { surface, effectiveness, .. } => f.surface_effectiveness[surface_index(surface)] *= effectiveness,
                Fault::StuckSurface { surface, at_deg: None, .. } => f.stuck[surface_index(surface)] = true,
                Fault::StuckSurface { surface, at_deg: Some(a), .. } => f.jammed_at_rad[surface_index(surface)] = Some(a.to_radians()),
                Fault::FloatingSurface { surface, .. } => f.surface_effectiveness[surface_index(surface)] = 0.0,
                Fault::RateLimit { surface, rate_dps, .. } => f.rate_limit_rad_s[surface_index(surface)] = Some(rate_dps.to_radians()),
                Fault::Saturation { surface, limit_deg, .. } => f.travel_limit_rad[surface_index(surface)] = Some(limit_deg.to_radians()),
                _ => {}
            }
        }
        f
    }

    /// What the controller sees at this tick, given the truth.
    pub fn sense(&mut self, t_s: f64, truth: &Signals) -> Signals {
        if self.truth.len() == self.sensor_history {
            self.truth.pop_front();
        }
        self.truth.push_back(*truth);
        let mut seen = *truth;
        let mask = self.active_mask(t_s);
        for i in bits(mask) {
            match self.faults[i] {
                Fault::SensorDelay { signal, ticks, .. } => {
                    let back = (ticks as usize).min(self.truth.len() - 1);
                    seen[signal.index()] = self.truth[self.truth.len() - 1 - back][signal.index()];
                }
                Fault::SensorFrozen { signal, .. } => {
                    let held = *self.frozen[i].get_or_insert(truth[signal.index()]);
                    seen[signal.index()] = held;
                }
                _ => {}
            }
        }
        for i in bits(mask) {
            match self.faults[i] {
                Fault::SensorBias { signal, bias, .. } => seen[signal.index()] += bias * signal.to_model(),
                Fault::SensorNoise { signal, sigma, .. } => {
                    let stream = self.streams[i].as_mut().expect("a noise fault has its stream");
                    let z: f64 = StandardNormal.sample(stream);
                    seen[signal.index()] += sigma * signal.to_model() * z;
                }
                _ => {}
            }
        }
        // A frozen fault that ended lets go of its value (a later one of the same signal freezes anew).
        for (i, f) in self.faults.iter().enumerate() {
            if matches!(f, Fault::SensorFrozen { .. }) && mask & (1 << i) == 0 {
                self.frozen[i] = None;
            }
        }
        seen
    }

    /// The command the plant applies at this tick, given the controller's answer, and its
    /// [`command`] status.
    pub fn command(&mut self, t_s: f64, answer: Controls) -> (Controls, u32) {
        if self.commands.len() == self.command_history {
            self.commands.pop_front();
        }
        self.commands.push_back(answer);
        let (mut applied, mut status) = (answer, command::FRESH);
        let mask = self.active_mask(t_s);
        for i in bits(mask) {
            if let Fault::CommandDelay { ticks, .. } = self.faults[i] {
                let back = (ticks as usize).min(self.commands.len() - 1);
                applied = self.commands[self.commands.len() - 1 - back];
                status = command::DELAYED;
                self.delayed_commands += 1;
            }
        }
        for i in bits(mask) {
            if let Fault::CommandDrop { probability, .. } = self.faults[i] {
                let stream = self.streams[i].as_mut().expect("a drop fault has its stream");
                let lost = stream.random::<f64>() < probability;
                if let (true, Some(last)) = (lost, self.last_applied) {
                    applied = last;
                    status = command::DROPPED;
                    self.dropped_commands += 1;
                }
            }
        }
        self.last_applied = Some(applied);
        (applied, status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scenario(faults: &str) -> Scenario {
        let text = format!(
            "name = \"t\"\nduration_s = 10.0\ndt_s = 0.01\n[command]\nwaypoints = [ {{ t_s = 0.0, velocity_fps = 3000.0, altitude_ft = 60000.0 }}, {{ t_s = 10.0, velocity_fps = 3000.0, altitude_ft = 60000.0 }} ]\n{faults}"
        );
        Scenario::parse(&text, Path::new("t.toml")).unwrap()
    }

    const TRUTH: Signals = [0.05, 0.0, 0.0, 0.01, 0.0, 3000.0, 60000.0];

    #[test]
    fn a_bias_moves_only_its_signal_by_its_size_while_active() {
        let mut inj = Injector::new(&scenario("[[fault]]\nkind = \"sensor-bias\"\nstart_s = 1.0\nend_s = 2.0\nsignal = \"alpha\"\nbias = 2.0\n"));
        assert_eq!(inj.sense(0.5, &TRUTH), TRUTH);
        let seen = inj.sense(1.5, &TRUTH);
        assert!((seen[0] - (0.05 + 2f64.to_radians())).abs() < 1e-15);
        assert_eq!(&seen[1..], &TRUTH[1..]);
        assert_eq!(inj.sense(2.0, &TRUTH), TRUTH);
        assert_eq!(inj.active_mask(1.5), 1);
        assert_eq!(inj.active_mask(2.0), 0);
    }

    #[test]
    fn a_delay_gives_the_value_of_n_ticks_ago_and_frozen_holds_the_first() {
        let mut inj =
            Injector::new(&scenario("[[fault]]\nkind = \"sensor-delay\"\nstart_s = 0.0\nsignal = \"q\"\nticks = 3\n[[fault]]\nkind = \"sensor-frozen\"\nstart_s = 0.05\nsignal = \"altitude\"\n"));
        for k in 0..10 {
            let mut truth = TRUTH;
            truth[3] = k as f64;
            truth[6] = 60000.0 + k as f64;
            let seen = inj.sense(k as f64 * 0.01, &truth);
            assert_eq!(seen[3], (k as f64 - 3.0).max(0.0), "q at tick {k}");
            assert_eq!(seen[6], if k < 5 { truth[6] } else { 60005.0 }, "h at tick {k}");
            assert_eq!(seen[0], TRUTH[0]);
        }
    }

    #[test]
    fn seeded_noise_has_its_sigma_and_repeats() {
        let s = scenario("[[fault]]\nkind = \"sensor-noise\"\nstart_s = 0.0\nsignal = \"p\"\nsigma = 0.5\nseed = 42\n");
        let draw = |s: &Scenario| {
            let mut inj = Injector::new(s);
            (0..20_000).map(|k| inj.sense(k as f64 * 0.01, &TRUTH)[2].to_degrees()).collect::<Vec<_>>()
        };
        let (a, b) = (draw(&s), draw(&s));
        assert_eq!(a, b);
        let n = a.len() as f64;
        let mean = a.iter().sum::<f64>() / n;
        let sd = (a.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        // 20,000 draws: the sample σ is within 2 % of 0.5 and the mean within 4 standard errors.
        assert!((sd - 0.5).abs() < 0.01 && mean.abs() < 4.0 * 0.5 / n.sqrt(), "mean {mean} sd {sd}");
    }

    #[test]
    fn dropped_commands_hold_the_last_applied_and_delay_replays_the_past() {
        let mut inj = Injector::new(&scenario("[[fault]]\nkind = \"command-drop\"\nstart_s = 1.0\nprobability = 0.3\nseed = 5\n"));
        let c = |e: f64| Controls { elevator_rad: e, ..Default::default() };
        let (mut dropped, mut last) = (0, 0.0);
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            let (applied, status) = inj.command(t, c(k as f64));
            if status == command::DROPPED {
                assert!(t >= 1.0);
                assert_eq!(applied.elevator_rad, last, "a dropped command holds the last applied one");
                dropped += 1;
            } else {
                assert_eq!(applied.elevator_rad, k as f64);
            }
            last = applied.elevator_rad;
        }
        assert_eq!(inj.dropped_commands, dropped);
        // 900 ticks at p = 0.3: 270 ± 4σ (σ ≈ 13.7).
        assert!((dropped as f64 - 270.0).abs() < 55.0, "{dropped} dropped");

        let mut inj = Injector::new(&scenario("[[fault]]\nkind = \"command-delay\"\nstart_s = 0.1\nticks = 4\n"));
        for k in 0..30 {
            let (applied, status) = inj.command(k as f64 * 0.01, c(k as f64));
            let want = if k < 10 { k as f64 } else { (k - 4) as f64 };
            assert_eq!(applied.elevator_rad, want, "tick {k}");
            assert_eq!(status, if k < 10 { command::FRESH } else { command::DELAYED });
        }
    }

    #[test]
    fn actuator_faults_map_to_their_surfaces() {
        let s = scenario(
            "[[fault]]\nkind = \"floating-surface\"\nstart_s = 1.0\nsurface = \"rudder\"\n[[fault]]\nkind = \"stuck-surface\"\nstart_s = 1.0\nsurface = \"left-stabilizer\"\nat_deg = 3.0\n[[fault]]\nkind = \"saturation\"\nstart_s = 1.0\nsurface = \"right-stabilizer\"\nlimit_deg = 4.0\n",
        );
        let inj = Injector::new(&s);
        assert_eq!(inj.surfaces(0.5), SurfaceFaults::default());
        let f = inj.surfaces(1.0);
        assert_eq!(f.surface_effectiveness, [1.0, 1.0, 0.0]);
        assert_eq!(f.jammed_at_rad, [Some(3f64.to_radians()), None, None]);
        assert_eq!(f.travel_limit_rad, [None, Some(4f64.to_radians()), None]);
        assert_eq!(inj.active_mask(1.0), 0b111);
    }
}
