//! The camera's X-Y positioning system (6.1, 6.3.2): a wheeled stage that carries the camera
//! over the zone the controller asks for. Its wheels slip, so a move ends off its target by
//! a fraction of its length; the vision system then servos on the zone's two LEDs until LED
//! A sits on its reference pixel (the chapter's conclusion: "a robust positioning system
//! that corrected errors due to wheel sliding was implemented using visual feedback").
//!
//! The stage only knows where it was told to go (its encoders count wheel turns, which the
//! slip fools); [`Stage::position_mm`] is where the camera really is, which only the
//! simulation and the frames it renders know.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The camera positioning system's visit to one zone (6.3.2: servoing on the LEDs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StageVisit {
    /// How far the wheels' slip left the camera from where it was sent, mm.
    pub slip_mm: f64,
    /// Visual-servo corrections made after the move.
    pub iterations: usize,
    /// Distance of LED A from its reference pixel at the frame that was used, px.
    pub residual_px: f64,
    /// Time of the move and the corrections, simulated s.
    pub time_s: f64,
}

/// The stage's mechanics and the servo's rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StageParams {
    /// Travel speed, mm/s (a belt-driven gantry of the kind the chapter's figure 7 shows).
    pub speed_mm_s: f64,
    /// Time to start and stop each move, s.
    pub settle_s: f64,
    /// Largest slip as a fraction of the move's length (each move draws its own within
    /// this, along the move).
    pub slip_fraction_max: f64,
    /// Standard deviation of the sideways error of a move, mm.
    pub sideways_sigma_mm: f64,
    /// The servo stops when LED A is this close to its reference pixel, px.
    pub tolerance_px: f64,
    /// Corrections allowed before the visit is given up.
    pub max_iterations: usize,
}

impl Default for StageParams {
    /// 2% slip at most: over the 350 mm between the default zones that is 7 mm, which keeps
    /// the LEDs (about 40 px from the frame's edge at the nominal place) in view.
    fn default() -> Self {
        StageParams {
            speed_mm_s: 250.0,
            settle_s: 0.15,
            slip_fraction_max: 0.02,
            sideways_sigma_mm: 0.3,
            tolerance_px: 0.5,
            max_iterations: 8,
        }
    }
}

/// The camera's carriage: where it really is, and the randomness of its wheels.
#[derive(Clone, Debug)]
pub struct Stage {
    params: StageParams,
    position_mm: [f64; 2],
    rng: ChaCha8Rng,
}

impl Stage {
    /// A stage standing at `position_mm` whose slips draw from `seed`.
    pub fn new(params: StageParams, position_mm: [f64; 2], seed: u64) -> Stage {
        Stage {
            params,
            position_mm,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x7374_6167_6500_0001),
        }
    }

    /// The stage's mechanics and the servo's rules.
    pub fn params(&self) -> &StageParams {
        &self.params
    }

    /// Where the camera really is (world x, y), mm.
    pub fn position_mm(&self) -> [f64; 2] {
        self.position_mm
    }

    /// Commands a move by `delta_mm` (world x, y); returns its duration, s. The carriage
    /// falls short along the move by the slip and strays a little sideways.
    pub fn move_by(&mut self, delta_mm: [f64; 2]) -> f64 {
        let len = delta_mm[0].hypot(delta_mm[1]);
        if len == 0.0 {
            return 0.0;
        }
        let slip = self.rng.random_range(0.0..=self.params.slip_fraction_max);
        let sideways =
            self.params.sideways_sigma_mm * gaussian(&mut self.rng) * len.min(50.0) / 50.0;
        let (ux, uy) = (delta_mm[0] / len, delta_mm[1] / len);
        let along = len * (1.0 - slip);
        self.position_mm[0] += ux * along - uy * sideways;
        self.position_mm[1] += uy * along + ux * sideways;
        self.params.settle_s + len / self.params.speed_mm_s
    }
}

/// A standard normal draw (Box-Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The servo's correction: the camera move (world x, y, mm) that brings LED A from `led_px`
/// to `reference_px`, for a camera looking straight down (image x along world +x, image y
/// along world -y) at `px_per_mm` on the LED plane. The LED moves against the camera.
pub fn correction_mm(led_px: [f64; 2], reference_px: [f64; 2], px_per_mm: f64) -> [f64; 2] {
    [
        (led_px[0] - reference_px[0]) / px_per_mm,
        -(led_px[1] - reference_px[1]) / px_per_mm,
    ]
}
