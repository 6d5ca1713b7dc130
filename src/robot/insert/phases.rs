//! The controller's steps in each phase of the insertion: tare, insert, search, centre
//! and retract, and the force laws they share (the press band, the compliance, the stall
//! test).

// The phases are the controller's own steps: they see its constants and types as it does.
use super::*;

impl Controller {
    /// Sums the second half of the tare cycles' raw readings, and sets the tare to their
    /// mean at the last.
    pub(super) fn tare_step(&mut self, cycles: usize, raw: &Wrench) {
        if cycles >= TARE_CYCLES / 2 {
            for i in 0..3 {
                self.tare_sum.force_n[i] += raw.force_n[i];
                self.tare_sum.torque_nmm[i] += raw.torque_nmm[i];
            }
        }
        self.phase = if cycles + 1 >= TARE_CYCLES {
            let n = (TARE_CYCLES - TARE_CYCLES / 2) as f64;
            for i in 0..3 {
                self.tare.force_n[i] = self.tare_sum.force_n[i] / n;
                self.tare.torque_nmm[i] = self.tare_sum.torque_nmm[i] / n;
            }
            Phase::Insert
        } else {
            Phase::Tare { cycles: cycles + 1 }
        };
    }

    /// Compliant descent; a stall above the mouth starts a search, deeper it is a jam.
    pub(super) fn insert_step(
        &mut self,
        r: &Reading,
        next: &mut Pose,
    ) -> std::result::Result<f64, String> {
        let (depth, fz) = (r.depth, r.fz);
        // Turning to the sensed torque straightens a peg against the walls, but near the
        // mouth the torque comes from an edge under the peg's face and would tilt it
        // further: hold the orientation there.
        let turn = self.hole.chamfer_width_mm > 0.0 || depth > self.mouth_depth + 1.0;
        comply(
            next,
            r.f_lat,
            if turn { r.t_h } else { Vec3::ZERO },
            self.hole_rot,
        );
        let mut down = 0.0;
        if fz < PRESS_FORCE_N {
            down = self.step_mm;
        } else if fz > MAX_FORCE_N {
            down = -0.05;
        }
        self.depth_log.push(depth);
        if stalled(&self.depth_log, fz) {
            self.depth_log.clear();
            if depth < self.mouth_depth {
                // On the top face, or with the face resting on the edge where the chamfer
                // meets the wall (no lateral force left to follow): search.
                let p = next.translation;
                let wobble = self.wobbles
                    && self.wobbled_from.is_none()
                    && self.hole.chamfer_width_mm == 0.0;
                if !wobble {
                    self.searches += 1;
                    if self.searches > MAX_SEARCHES {
                        return Err(stall_reason(depth, fz, r.f_lat));
                    }
                }
                self.phase = if wobble {
                    self.wobbled_from = Some([f64::from(p.x), f64::from(p.y)]);
                    Phase::Wobble {
                        upright: next.rotation,
                        phi_rad: 0.0,
                        tilt_rad: 0.0,
                        base_depth_mm: depth.max(0.0),
                        entered_rad: None,
                        was_dipped: true,
                    }
                } else {
                    Phase::Search {
                        centre: [f64::from(p.x), f64::from(p.y)],
                        theta: 0.0,
                        base_depth_mm: depth.max(0.0),
                    }
                };
            } else {
                self.jams += 1;
                if self.jams > MAX_JAMS {
                    return Err(format!(
                        "jammed at depth {depth:.2} mm ({fz:.1} N) after {MAX_JAMS} \
                         recoveries"
                    ));
                }
                self.phase = Phase::Retract { left_mm: 1.0 };
            }
        }
        Ok(down)
    }

    /// One step along the search spiral about `centre`, until the peg slips past the
    /// chamfer's edge (insert again) or dips into the hole's edge (centre on it).
    pub(super) fn search_step(
        &mut self,
        r: &Reading,
        next: &mut Pose,
        centre: [f64; 2],
        theta: f64,
        base_depth_mm: f64,
    ) -> std::result::Result<f64, String> {
        let depth = r.depth;
        // A search that started below the block top is at the chamfer's lower edge.
        let at_mouth = base_depth_mm >= 0.3;
        if at_mouth && depth > base_depth_mm + 0.3 {
            // Slipped past the edge at the bottom of the chamfer: the walls guide it.
            self.phase = Phase::Insert;
            self.depth_log.clear();
            return Ok(0.0);
        }
        if !at_mouth && depth > base_depth_mm + DIP_MM {
            // The side that dropped is where the peg's top leans (wrist deflection).
            let lean = self.hole_rot.inverse()
                * (self.cell.peg_pose().rotation * Vec3::Z - next.rotation * Vec3::Z);
            let l = f64::from(lean.x).hypot(f64::from(lean.y)).max(1e-9);
            self.phase = Phase::Centre {
                dir: [f64::from(lean.x) / l, f64::from(lean.y) / l],
                moved_mm: 0.0,
                upright: None,
            };
            self.depth_log.clear();
            return Ok(0.0);
        }
        // At the mouth the chamfer has already brought the peg within a fraction of a
        // mm; a light press keeps its edge from digging in.
        let (radius, press) = if at_mouth {
            (MOUTH_SEARCH_RADIUS_MM, SEARCH_FORCE_N)
        } else {
            (CAPTURE_RADIUS_MM, SEARCH_FORCE_N)
        };
        let r_mm = SPIRAL_PITCH_MM * theta / std::f64::consts::TAU;
        if r_mm > radius {
            return Err(if !at_mouth {
                format!(
                    "no hole found within the {CAPTURE_RADIUS_MM} mm search radius (spiral, \
                     {SPIRAL_PITCH_MM} mm pitch)"
                )
            } else {
                stall_reason(depth, r.fz, r.f_lat)
            });
        }
        let ds = SPIRAL_SPEED_MM_S * CONTROL_PERIOD_S;
        let theta = theta + ds / r_mm.max(0.3);
        let r_mm = SPIRAL_PITCH_MM * theta / std::f64::consts::TAU;
        next.translation.x = (centre[0] + r_mm * theta.cos()) as f32;
        next.translation.y = (centre[1] + r_mm * theta.sin()) as f32;
        self.phase = Phase::Search {
            centre,
            theta,
            base_depth_mm,
        };
        Ok(press_step(r.fz, press - 0.3, press + 0.7, 0.05))
    }

    /// One step of the wobble: tilt the peg about its tip towards a direction that turns,
    /// pressing lightly, until its lowest point dips into the hole (then centre along
    /// that direction); after [`WOBBLE_TURNS`] without a dip, bring it upright and spiral.
    pub(super) fn wobble_step(
        &mut self,
        r: &Reading,
        next: &mut Pose,
        upright: Quat,
        [phi_rad, tilt_rad]: [f64; 2],
        base_depth_mm: f64,
        (entered_rad, was_dipped): (Option<f64>, bool),
    ) -> std::result::Result<f64, String> {
        let returning = phi_rad > WOBBLE_TURNS * std::f64::consts::TAU;
        let low = self.lowest_depth_mm();
        let full_tilt = tilt_rad >= WOBBLE_TILT_RAD;
        let dipped = full_tilt && low > base_depth_mm + DIP_MM;
        // The lowest point dips over the hole's edge on an arc of directions centred on
        // the hole's: its middle is the way to go. Where the tilt started inside that arc
        // its beginning is unknown, so the arc counts from the next entry into it.
        let entered_rad = match entered_rad {
            None if full_tilt && dipped && !was_dipped && !returning => Some(phi_rad),
            e => e,
        };
        let was_dipped = if full_tilt { dipped } else { true };
        if let Some(e) = entered_rad
            && (!dipped || phi_rad - e >= std::f64::consts::PI)
        {
            let dir = 0.5 * (e + phi_rad - WOBBLE_TURN_RAD);
            self.phase = Phase::Centre {
                dir: [dir.cos(), dir.sin()],
                moved_mm: 0.0,
                upright: Some(upright),
            };
            self.depth_log.clear();
            return Ok(0.0);
        }
        let (phi_rad, tilt_rad) = if returning {
            (phi_rad, (tilt_rad - ANGULAR_MAX_RAD).max(0.0))
        } else if tilt_rad < WOBBLE_TILT_RAD {
            (phi_rad, (tilt_rad + ANGULAR_MAX_RAD).min(WOBBLE_TILT_RAD))
        } else {
            (phi_rad + WOBBLE_TURN_RAD, tilt_rad)
        };
        next.rotation = tilted(self.hole_rot, upright, phi_rad, tilt_rad);
        if returning && tilt_rad == 0.0 {
            let p = next.translation;
            self.phase = Phase::Search {
                centre: [f64::from(p.x), f64::from(p.y)],
                theta: 0.0,
                base_depth_mm,
            };
            return Ok(0.0);
        }
        self.phase = Phase::Wobble {
            upright,
            phi_rad,
            tilt_rad,
            base_depth_mm,
            entered_rad,
            was_dipped,
        };
        Ok(light_press(r.fz))
    }

    /// How far the lowest point of the peg's bottom outline lies below the block top, mm
    /// (from the wrist's deflection, as the tip's depth).
    fn lowest_depth_mm(&self) -> f64 {
        self.outline_depths_mm().fold(f64::MIN, f64::max)
    }

    /// How far the highest point of the peg's bottom outline lies below the block top, mm.
    fn highest_depth_mm(&self) -> f64 {
        self.outline_depths_mm().fold(f64::MAX, f64::min)
    }

    /// The depths below the block top of the peg's bottom outline's points, mm.
    fn outline_depths_mm(&self) -> impl Iterator<Item = f64> + '_ {
        let pose = self.cell.peg_pose();
        let z = -(self.length / 2.0) as f32;
        self.outline_mm.iter().map(move |p| {
            let w = pose.transform_point(Vec3::new(p[0] as f32, p[1] as f32, z));
            -f64::from(self.hole.to_local(w).z)
        })
    }

    /// One lateral step along `dir` with a light press, until the peg is in and upright;
    /// a peg tilted by the wobble is turned back to `upright` once it has dropped in.
    pub(super) fn centre_step(
        &mut self,
        r: &Reading,
        next: &mut Pose,
        dir: [f64; 2],
        moved_mm: f64,
        upright: Option<Quat>,
    ) -> std::result::Result<f64, String> {
        let axis = self.cell.peg_pose().rotation * Vec3::Z;
        let tilt = f64::from(axis.z).clamp(-1.0, 1.0).acos();
        if let Some(up) = upright.filter(|_| self.highest_depth_mm() > INSIDE_MM) {
            // The whole face is below the block top: the peg is in the hole. Yield to the
            // wall the centring pressed it against, and bring it upright.
            comply(next, r.f_lat, Vec3::ZERO, self.hole_rot);
            let left = turn_towards(next, up);
            self.phase = if left > 1e-5 {
                Phase::Centre {
                    dir,
                    moved_mm,
                    upright: Some(up),
                }
            } else {
                // Upright as the gripper holds it: the insertion's compliance does the rest.
                self.depth_log.clear();
                Phase::Insert
            };
            return Ok(light_press(r.fz));
        }
        if upright.is_none() && r.depth > CENTRED_DEPTH_MM && tilt < CENTRED_TILT_RAD {
            self.phase = Phase::Insert;
            self.depth_log.clear();
            return Ok(0.0);
        }
        if let Some(up) = upright.filter(|_| moved_mm > CENTRE_TRAVEL_MM) {
            // The wobble's direction led past the hole: back off upright to where the
            // wobble began, and spiral from there.
            self.phase = Phase::Return {
                upright: up,
                left_mm: 1.0,
            };
            return Ok(0.0);
        }
        if moved_mm > CENTRE_TRAVEL_MM {
            return Err(format!(
                "lost the hole: the peg dipped into its edge but did not drop in \
                 after {moved_mm:.1} mm of centring"
            ));
        }
        let mut dir = dir;
        if let Some(up) = upright {
            // A square's wobble tells only the quadrant of the hole (its lowest corner
            // dips alike for any direction within it), so the peg moves along the
            // diagonal until a wall of the hole stops one axis; it then goes on along the
            // other alone, since pressing on into the wall only lets friction hold it.
            if self.peg_cornered {
                for i in 0..2 {
                    if dir[i] * r.f_lat[i] < 0.0 && r.f_lat[i].abs() > WALL_FORCE_N {
                        dir[i] = 0.0;
                        let other = &mut dir[1 - i];
                        *other = other.signum();
                    }
                }
            }
            // Lean the peg's lowest point the way it moves.
            turn_towards(
                next,
                tilted(self.hole_rot, up, dir[1].atan2(dir[0]), WOBBLE_TILT_RAD),
            );
        }
        let d = CENTRE_STEP_MM;
        next.translation +=
            self.hole_rot * Vec3::new((dir[0] * d) as f32, (dir[1] * d) as f32, 0.0);
        self.phase = Phase::Centre {
            dir,
            moved_mm: moved_mm + d,
            upright,
        };
        Ok(light_press(r.fz))
    }

    /// One step of going back, upright and `left_mm` up, to where the wobble began; gives
    /// the step down (negative).
    pub(super) fn return_step(&mut self, next: &mut Pose, upright: Quat, left_mm: f64) -> f64 {
        let up = 0.1f64.min(left_mm);
        let turn_left = turn_towards(next, upright);
        let o = self
            .wobbled_from
            .unwrap_or([f64::from(next.translation.x), f64::from(next.translation.y)]);
        let d = Vec3::new(
            (o[0] - f64::from(next.translation.x)) as f32,
            (o[1] - f64::from(next.translation.y)) as f32,
            0.0,
        );
        let l = d.length();
        let s = l.min(RETURN_STEP_MM);
        if l > 0.0 {
            next.translation += d * (s / l);
        }
        self.phase = if left_mm - up <= 1e-9 && l - s <= 1e-6 && turn_left <= 1e-5 {
            self.depth_log.clear();
            Phase::Insert
        } else {
            Phase::Return {
                upright,
                left_mm: left_mm - up,
            }
        };
        -up
    }

    /// One step of backing off from a jam; gives the step down (negative).
    pub(super) fn retract_step(&mut self, next: &mut Pose, left_mm: f64) -> f64 {
        // A jam is a peg wedged askew: while backing off, turn the gripper so that the
        // peg's axis (the gripper's plus the wrist's measured deflection) comes upright,
        // a little per cycle.
        let axis = self.cell.peg_pose().rotation * Vec3::Z;
        let (ax, angle) = Quat::from_rotation_arc(axis, self.hole_rot * Vec3::Z).to_axis_angle();
        let turn = angle.min(RETRACT_TURN_RAD);
        if turn > 1e-5 {
            next.rotation = (Quat::from_axis_angle(ax, turn) * next.rotation).normalize();
        }
        let up = 0.1f64.min(left_mm);
        self.phase = if left_mm - up <= 1e-9 {
            Phase::Insert
        } else {
            Phase::Retract {
                left_mm: left_mm - up,
            }
        };
        -up
    }
}

/// The orientation `upright` tilted by `tilt_rad` about the peg's tip so that its side
/// towards `phi_rad` (hole frame, from the hole's x axis) goes down.
fn tilted(hole_rot: Quat, upright: Quat, phi_rad: f64, tilt_rad: f64) -> Quat {
    let axis = hole_rot * Vec3::new(-phi_rad.sin() as f32, phi_rad.cos() as f32, 0.0);
    (Quat::from_axis_angle(axis, tilt_rad as f32) * upright).normalize()
}

/// Turns `next` towards `target` by at most [`ANGULAR_MAX_RAD`]; gives the turn left, rad.
fn turn_towards(next: &mut Pose, target: Quat) -> f32 {
    let (ax, angle) = (target * next.rotation.inverse()).to_axis_angle();
    let turn = angle.min(ANGULAR_MAX_RAD as f32);
    if turn > 0.0 {
        next.rotation = (Quat::from_axis_angle(ax, turn) * next.rotation).normalize();
    }
    angle - turn
}

/// The light press of the wobble and the centring ([`CENTRE_FORCE_N`]): the step down.
fn light_press(fz: f64) -> f64 {
    press_step(fz, CENTRE_FORCE_N - 0.5, CENTRE_FORCE_N + 1.0, 0.03)
}

/// Holds an axial force between `low` and `high`: a step of `step` mm down below it, up
/// above it, none inside.
fn press_step(fz: f64, low: f64, high: f64, step: f64) -> f64 {
    if fz < low {
        step
    } else if fz > high {
        -step
    } else {
        0.0
    }
}

/// Admittance: yield to the sensed lateral force and torque (hole frame).
fn comply(next: &mut Pose, f_lat: [f64; 2], torque: Vec3, hole_rot: Quat) {
    let clamp = |v: f64, m: f64| v.clamp(-m, m);
    let mut d = [0.0f64; 2];
    let mag = f_lat[0].hypot(f_lat[1]);
    if mag > LATERAL_DEADBAND_N {
        let scale = (mag - LATERAL_DEADBAND_N) / mag;
        for i in 0..2 {
            d[i] = clamp(LATERAL_GAIN_MM_N * f_lat[i] * scale, LATERAL_MAX_MM);
        }
    }
    next.translation += hole_rot * Vec3::new(d[0] as f32, d[1] as f32, 0.0);
    let t = [
        f64::from(torque.x),
        f64::from(torque.y),
        f64::from(torque.z),
    ];
    let tmag = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    if tmag > ANGULAR_DEADBAND_NMM {
        let scale = (tmag - ANGULAR_DEADBAND_NMM) / tmag;
        let w: Vec<f64> = t
            .iter()
            .map(|v| clamp(ANGULAR_GAIN_RAD_NMM * v * scale, ANGULAR_MAX_RAD))
            .collect();
        let axis = hole_rot * Vec3::new(w[0] as f32, w[1] as f32, w[2] as f32);
        next.rotation = (Quat::from_scaled_axis(axis) * next.rotation).normalize();
    }
}

/// Why the controller gives up on a peg that does not get past the mouth.
fn stall_reason(depth: f64, fz: f64, f_lat: [f64; 2]) -> String {
    if depth < 0.3 {
        format!(
            "no hole found: the peg rests on the block top (depth {depth:.2} mm, {fz:.1} N) \
             after {MAX_SEARCHES} spiral searches"
        )
    } else {
        format!(
            "refused: the peg does not pass the hole mouth (stalled at depth {depth:.2} mm, \
             {fz:.1} N axial, {:.1} N lateral, after a search); its shape or orientation \
             does not match the hole",
            f_lat[0].hypot(f_lat[1])
        )
    }
}

/// Whether the depth has not grown over the last [`STALL_CYCLES`] while pressing.
fn stalled(depths: &[f64], fz: f64) -> bool {
    if depths.len() <= STALL_CYCLES || fz < 0.8 * PRESS_FORCE_N {
        return false;
    }
    let recent = &depths[depths.len() - STALL_CYCLES..];
    let before = depths[depths.len() - STALL_CYCLES - 1];
    let best = recent.iter().cloned().fold(f64::MIN, f64::max);
    best - before < 0.05
}
