//! The insertion as a step-by-step episode: the reinforcement-learning interface to the
//! cell (reset, then one control cycle per step), which the controller itself can also
//! drive through [`Episode::scripted_action`].
//!
//! A step is one control cycle ([`CONTROL_PERIOD_S`], six 2 ms physics steps): the action
//! moves the commanded compliance centre by (dx, dy, dz) in the hole frame (z up, so
//! inserting is dz < 0) and turns it by d-yaw about the hole axis, then the cell runs the
//! cycle and the sensors are read. [`Episode::reset`] builds the cell with the peg held
//! [`HANDOVER_HEIGHT_MM`] above where vision reported the hole (the start error away from
//! the true hole) and runs the controller's tare in free air, so that the first
//! observation is a tared wrench.
//!
//! The reward of a step is its depth progress less a force penalty:
//! `(depth_after - depth_before) / 1 mm - FORCE_PENALTY_PER_N * max(0, |F| - MAX_FORCE_N)`,
//! with `|F|` the sensed contact force's magnitude after the step; nothing else (no bonus
//! for success), so that an episode's return is its depth gained less its overload.
//!
//! The episode is *terminated* when 3/4 of the peg is inside the hole and pressing on the
//! floor (the controller's own end; [`Step::success`] then also checks that the tip is
//! on the hole axis, as the controller's report does), when the peg went below the block
//! top deeper than the hole (it missed the block), when the arm cannot follow the
//! command, or at the controller's [`TIME_CAP_S`]; it is *truncated* after
//! [`EpisodeSpec::max_steps`] steps (140 by default, the chapter's count).

use super::*;

/// The steps after which an episode is truncated by default: the chapter's 140 motion
/// steps.
pub const DEFAULT_MAX_STEPS: usize = NOMINAL_STEPS;

/// Penalty per newton of contact force above [`MAX_FORCE_N`], reward units (1 = 1 mm of
/// depth): 0.1, so that pressing 10 N over the controller's own ceiling for one cycle
/// costs what 1 mm of depth earns. Plausible range 0.01 to 1.
pub const FORCE_PENALTY_PER_N: f64 = 0.1;

/// How far the controller's motion step is multiplied in an episode by default: 2, so
/// that its insertion (the handover height, 3/4 of the peg and the stalls where it
/// presses) fits in the chapter's 140 steps; at 1 (the twin's `twin insert` pace,
/// 0.214 mm a cycle) it needs about 160 to 250 cycles. Plausible range 1 to 3 (above 3
/// the press overshoots the 15 N ceiling).
pub const DEFAULT_PACE: f64 = 2.0;

/// The bounds of an action, each component in `[-bound, +bound]`: the largest moves one
/// control cycle may command.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionBounds {
    /// Lateral move per cycle, mm: the controller's largest admittance step
    /// (0.12 mm, what its lateral gain gives at 4 N).
    pub lateral_mm: f64,
    /// Axial move per cycle, mm: the episode's motion step.
    pub axial_mm: f64,
    /// Turn about the hole axis per cycle, rad: the controller's largest angular
    /// admittance step (0.002 rad).
    pub yaw_rad: f64,
}

/// One step's command: a move of the compliance centre in the hole frame and a turn about
/// the hole axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Action {
    /// Move along the hole frame's x, y, z, mm (z up: inserting is negative).
    pub d_mm: [f64; 3],
    /// Turn about the hole axis, rad (counter-clockwise seen from above).
    pub dyaw_rad: f64,
}

/// What the agent sees after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observation {
    /// Sensed contact force (wrist reading less the tare), hole frame, N.
    pub force_n: [f64; 3],
    /// Sensed contact torque about the compliance centre, hole frame, N mm.
    pub torque_nmm: [f64; 3],
    /// Depth of the peg tip below the block top, mm (negative above it), from the wrist's
    /// deflection as the controller has it.
    pub depth_mm: f64,
    /// The hole's pose as vision reported it: x, y in the hole frame (mm; the true hole is
    /// at 0, 0, so this is the start error) and its yaw, degrees.
    pub reported_pose: [f64; 3],
    /// The commanded compliance centre relative to the reported hole: x, y, z, mm (hole
    /// frame, z from the handover height's tip level) and yaw, degrees.
    pub command: [f64; 4],
}

/// The outcome of one step.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// What the sensors read after the step.
    pub observation: Observation,
    /// Depth progress less the force penalty (module documentation).
    pub reward: f64,
    /// The episode ended: inserted, missed, or the arm could not follow.
    pub terminated: bool,
    /// The episode reached its step limit without ending.
    pub truncated: bool,
    /// Whether the peg is in: 3/4 of it inside, on the hole axis.
    pub success: bool,
    /// Why the episode ended without success (`None` while it runs or on success).
    pub reason: Option<String>,
}

/// The start error of an episode: where vision's report leaves the peg against the true
/// hole, and how the peg sits in the gripper.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StartError {
    /// Lateral error of the reported hole position, mm (hole frame x, y).
    pub offset_mm: [f64; 2],
    /// Turn of the peg about its axis in the gripper, degrees.
    pub angle_deg: f64,
    /// Tilt of the peg in the gripper about the hole frame's x axis, degrees.
    pub tilt_deg: f64,
}

/// The distribution start errors are drawn from when an episode is not given one.
///
/// Lateral: each axis normal with [`StartDistribution::offset_sigma_mm`], the draw
/// clipped to the disc of [`StartDistribution::offset_max_mm`]; turn and tilt: uniform
/// within their bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartDistribution {
    /// Standard deviation of each lateral axis, mm.
    pub offset_sigma_mm: f64,
    /// Largest lateral error, mm.
    pub offset_max_mm: f64,
    /// Largest turn, degrees.
    pub angle_max_deg: f64,
    /// Largest tilt, degrees.
    pub tilt_max_deg: f64,
}

impl StartDistribution {
    /// The chapter's vision errors where the controller can take them. Chamfered: sigma
    /// 0.69 mm per axis (a Rayleigh mean of 0.86 mm, the chapter's Table 1 mean position
    /// error), clipped at the 2 mm search radius, turns within 1 degree and tilts within
    /// 1 degree (the controller's tested capture range). Chamferless: sigma 0.35 mm,
    /// clipped at 1 mm, turns within 0.3 degree and tilts within 0.5 degree (a square
    /// turned by 1 degree is wider than its 25.1 mm hole). Plausible ranges: sigma 0.1 to
    /// 1.5 mm, the clip 0.5 to 3 mm, turns 0 to 5 degrees.
    pub fn for_chamfer(chamfer: bool) -> StartDistribution {
        if chamfer {
            StartDistribution {
                offset_sigma_mm: 0.69,
                offset_max_mm: 2.0,
                angle_max_deg: 1.0,
                tilt_max_deg: 1.0,
            }
        } else {
            StartDistribution {
                offset_sigma_mm: 0.35,
                offset_max_mm: 1.0,
                angle_max_deg: 0.3,
                tilt_max_deg: 0.5,
            }
        }
    }

    /// One start error drawn with `rng`.
    pub fn draw(&self, rng: &mut ChaCha8Rng) -> StartError {
        use rand::RngExt as _;
        // Box-Muller: two normals from two uniforms, so that the draw depends on the seed
        // alone and no distribution crate's algorithm.
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random();
        let r = (-2.0 * u1.ln()).sqrt() * self.offset_sigma_mm;
        let (mut x, mut y) = (
            r * (std::f64::consts::TAU * u2).cos(),
            r * (std::f64::consts::TAU * u2).sin(),
        );
        let len = x.hypot(y);
        if len > self.offset_max_mm {
            x *= self.offset_max_mm / len;
            y *= self.offset_max_mm / len;
        }
        let mut uniform = |m: f64| m * (2.0 * rng.random::<f64>() - 1.0);
        StartError {
            offset_mm: [x, y],
            angle_deg: uniform(self.angle_max_deg),
            tilt_deg: uniform(self.tilt_max_deg),
        }
    }
}

/// What an episode is: the peg and hole, the start error, the seed and the limits.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeSpec {
    /// Which peg and hole.
    pub shape: crate::shape::Class,
    /// Whether the hole has the chamfer.
    pub chamfer: bool,
    /// The start error; drawn from [`StartDistribution::for_chamfer`] with the seed when
    /// `None`.
    pub start: Option<StartError>,
    /// Seed of the start error's draw and of the sensor noise.
    pub seed: u64,
    /// Steps after which the episode is truncated.
    pub max_steps: usize,
    /// The motion step's multiple of the controller's ([`DEFAULT_PACE`]).
    pub pace: f64,
}

impl EpisodeSpec {
    /// An episode of `shape` with the defaults: a drawn start error, 140 steps, pace 2.
    pub fn new(shape: crate::shape::Class, chamfer: bool, seed: u64) -> EpisodeSpec {
        EpisodeSpec {
            shape,
            chamfer,
            start: None,
            seed,
            max_steps: DEFAULT_MAX_STEPS,
            pace: DEFAULT_PACE,
        }
    }
}

/// A running insertion episode (module documentation).
pub struct Episode {
    c: Controller,
    start: StartError,
    bounds: ActionBounds,
    max_steps: usize,
    steps: usize,
    last: Reading,
    /// The commanded compliance centre at the handover, for the observation.
    origin: Pose,
    ended: Option<Step>,
    peak_force_n: f64,
}

impl Episode {
    /// Builds the cell for `spec`, runs the tare, and gives the episode with its first
    /// observation.
    pub fn reset(scene: &Scene, spec: &EpisodeSpec) -> Result<(Episode, Observation)> {
        if !(spec.pace.is_finite() && spec.pace > 0.0 && spec.pace <= 10.0) {
            return Err(RobotError::Request(format!(
                "episode: pace {} is outside (0, 10]",
                spec.pace
            )));
        }
        if spec.max_steps == 0 {
            return Err(RobotError::Request(
                "episode: max_steps must be at least 1".to_string(),
            ));
        }
        let start = match spec.start {
            Some(s) => s,
            None => {
                // A stream of its own, apart from the sensor noise's seed.
                let mut rng = ChaCha8Rng::seed_from_u64(spec.seed ^ 0x5EED_57A7_0000_0000);
                StartDistribution::for_chamfer(spec.chamfer).draw(&mut rng)
            }
        };
        let req = InsertRequest {
            shape: spec.shape,
            chamfer: spec.chamfer,
            offset_mm: start.offset_mm,
            angle_deg: start.angle_deg,
            tilt_deg: start.tilt_deg,
            seed: spec.seed,
        };
        check_request(&req)?;
        let mut c = Controller::new(scene, &req)?;
        c.step_mm *= spec.pace;
        // The agent moves in x, y, z and yaw: the scripted baseline it is measured
        // against cannot tilt either, so it searches by the spiral alone.
        c.wobbles = false;
        let origin = c.cmd;
        // The controller's tare, in free air: its own decisions, no motion.
        let last = loop {
            let r = c.sense();
            if !matches!(c.phase, Phase::Tare { .. }) {
                break r;
            }
            let mut next = c.cmd;
            let _ = c.decide(&r, &mut next);
            c.act(c.cmd);
        };
        let bounds = ActionBounds {
            lateral_mm: LATERAL_MAX_MM,
            axial_mm: c.step_mm,
            yaw_rad: ANGULAR_MAX_RAD,
        };
        let episode = Episode {
            c,
            start,
            bounds,
            max_steps: spec.max_steps,
            steps: 0,
            last,
            origin,
            ended: None,
            peak_force_n: 0.0,
        };
        let obs = episode.observation();
        Ok((episode, obs))
    }

    /// The largest move of one step per component.
    pub fn bounds(&self) -> ActionBounds {
        self.bounds
    }

    /// The start error the episode began with (given or drawn).
    pub fn start_error(&self) -> StartError {
        self.start
    }

    /// Steps taken since the reset.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Largest sensed contact force magnitude since the reset, N.
    pub fn peak_force_n(&self) -> f64 {
        self.peak_force_n
    }

    /// The simulated time since the handover, s.
    pub fn time_s(&self) -> f64 {
        self.c.t_s
    }

    /// The observation of the current state.
    pub fn observation(&self) -> Observation {
        let r = &self.last;
        let inv = self.c.hole_rot.inverse();
        let d = inv * (self.c.cmd.translation - self.origin.translation);
        let turn = (self.c.cmd.rotation * self.origin.rotation.inverse()).to_scaled_axis();
        let f = self.c.trace.last().map_or([0.0; 3], |t| t.force_n);
        Observation {
            force_n: f,
            torque_nmm: [f64::from(r.t_h.x), f64::from(r.t_h.y), f64::from(r.t_h.z)],
            depth_mm: r.depth,
            reported_pose: [
                self.start.offset_mm[0],
                self.start.offset_mm[1],
                f64::from(self.c.hole_rot.to_scaled_axis().z).to_degrees(),
            ],
            command: [
                f64::from(d.x),
                f64::from(d.y),
                f64::from(d.z),
                f64::from(turn.z).to_degrees(),
            ],
        }
    }

    /// What the controller would command now (its own decision on the last reading), as
    /// an action, or `None` once it has given up (the reason is then in its report). Its
    /// turns about the hole frame's x and y axes (under 0.002 rad a cycle) are left out:
    /// the baseline has the agent's four degrees of freedom. It advances the controller's
    /// phase, so it is for driving the episode with, once per step.
    pub fn scripted_action(&mut self) -> Option<Action> {
        let cmd = self.c.cmd;
        let mut next = cmd;
        let down = self.c.decide(&self.last, &mut next).ok()?;
        let inv = self.c.hole_rot.inverse();
        let d = inv * (next.translation - cmd.translation);
        let (twist_axis, twist) = (next.rotation * cmd.rotation.inverse()).to_axis_angle();
        let dyaw = f64::from(twist_axis.z * twist);
        Some(Action {
            d_mm: [f64::from(d.x), f64::from(d.y), f64::from(d.z) - down],
            dyaw_rad: dyaw,
        })
    }

    /// Runs one control cycle with `action` (each component clipped to its bound; a
    /// component that is not finite counts as 0) and gives what followed. After the
    /// episode ended, gives its last step again.
    pub fn step(&mut self, action: Action) -> Step {
        if let Some(end) = &self.ended {
            return end.clone();
        }
        let b = self.bounds;
        let clip = |v: f64, m: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
        let d = [
            clip(action.d_mm[0], b.lateral_mm),
            clip(action.d_mm[1], b.lateral_mm),
            clip(action.d_mm[2], b.axial_mm),
        ];
        let dyaw = clip(action.dyaw_rad, b.yaw_rad);
        let depth_before = self.last.depth;
        let mut next = self.c.cmd;
        next.translation += self.c.hole_rot * Vec3::new(d[0] as f32, d[1] as f32, d[2] as f32);
        next.rotation = (Quat::from_rotation_z(dyaw as f32) * next.rotation).normalize();
        if d[2] < 0.0 {
            self.c.steps += 1;
        }
        self.steps += 1;
        let end = match self.c.follow(&next) {
            Ok(()) => {
                self.c.act(next);
                self.last = self.c.sense();
                self.c.finished(&self.last)
            }
            Err(e) => Some(Err(e.to_string())),
        };
        let f = self.c.trace.last().map_or([0.0; 3], |t| t.force_n);
        let f_mag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        self.peak_force_n = self.peak_force_n.max(f_mag);
        let reward =
            (self.last.depth - depth_before) - FORCE_PENALTY_PER_N * (f_mag - MAX_FORCE_N).max(0.0);
        let (terminated, success, reason) = match end {
            None => (false, false, None),
            Some(Ok(())) => {
                let tip = self.c.hole.to_local(self.c.cell.peg_tip_mm());
                let lateral = f64::from(tip.x).hypot(f64::from(tip.y));
                if lateral < 0.5 {
                    (true, true, None)
                } else {
                    (
                        true,
                        false,
                        Some(format!(
                            "reached depth {:.2} mm but {lateral:.2} mm off the hole axis",
                            self.last.depth
                        )),
                    )
                }
            }
            Some(Err(why)) => (true, false, Some(why)),
        };
        let truncated = !terminated && self.steps >= self.max_steps;
        let step = Step {
            observation: self.observation(),
            reward,
            terminated,
            truncated,
            success,
            reason,
        };
        if terminated || truncated {
            self.ended = Some(step.clone());
        }
        step
    }
}
