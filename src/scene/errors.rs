//! The cell's error sources, each a group of scene keys that one mechanism owns, and the
//! ideal value of each: what the error budget switches on and off
//! (`docs/error-sources.md` gives each value's origin).

use super::{
    CellTiming, Finite, Gripper, HoleAngle, RecognizerMethod, Registration, RobotErrors, Scene,
    VisionSystem,
};

/// One source of the real cell's errors and times, as the scene models it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ErrorSource {
    /// The lens's radial and tangential distortion (`camera.distortion`).
    Lens,
    /// The camera's tilt (`camera.tilt_deg`), and a vision system that does not know the
    /// camera (`recognizer.camera_model = false`): the part's top seen at the LED plane's
    /// scale.
    Mount,
    /// The LEDs' places in the robot's frame known only to a hand measurement or a
    /// touch-up with the arm (`registration.method`, `zones[].led_a_error_mm`,
    /// `led_b_error_mm`).
    Registration,
    /// The arm's kinematic errors, backlash, deadband and tool error (`robot`).
    Arm,
    /// The parallel jaws that move the peg as they close (`gripper.model`).
    Grasp,
    /// The chapter's own recognition algorithms (`recognizer.method`), and its zone 2's
    /// hole angle taken from the fixture rather than measured (`recognizer.hole_angle`).
    Method,
    /// The controller's step and the machines' speeds (`timing`).
    Timing,
}

impl ErrorSource {
    /// Every source, in the order reports list them.
    pub const ALL: [ErrorSource; 7] = [
        ErrorSource::Lens,
        ErrorSource::Mount,
        ErrorSource::Registration,
        ErrorSource::Arm,
        ErrorSource::Grasp,
        ErrorSource::Method,
        ErrorSource::Timing,
    ];

    /// The source's short name, as reports and the command line write it.
    pub fn name(self) -> &'static str {
        match self {
            ErrorSource::Lens => "lens",
            ErrorSource::Mount => "mount",
            ErrorSource::Registration => "registration",
            ErrorSource::Arm => "arm",
            ErrorSource::Grasp => "grasp",
            ErrorSource::Method => "method",
            ErrorSource::Timing => "timing",
        }
    }

    /// One line on what the source is.
    pub fn describe(self) -> &'static str {
        match self {
            ErrorSource::Lens => "lens distortion (Brown-Conrady k1, k2, p1, p2), uncorrected",
            ErrorSource::Mount => {
                "camera tilt, and part tops seen at the LED plane's scale (no camera model)"
            }
            ErrorSource::Registration => "the LEDs' places in the robot's frame, measured by hand",
            ErrorSource::Arm => {
                "the arm's kinematic errors, backlash, servo deadband and tool offset"
            }
            ErrorSource::Grasp => "parallel jaws that centre and turn the peg as they close",
            ErrorSource::Method => {
                "the chapter's integer-pixel centroid and longest-chord orientation; \
                 the hole's angle from its fixture"
            }
            ErrorSource::Timing => "the controller's serial step, the arm's speed override",
        }
    }

    /// The source of `name`, if it names one.
    pub fn from_name(name: &str) -> Option<ErrorSource> {
        ErrorSource::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether `scene` has this source switched on (any of its keys off its ideal value).
    pub fn is_on(self, scene: &Scene) -> bool {
        let mut ideal = scene.clone();
        self.switch_off(&mut ideal);
        ideal != *scene
    }

    /// Sets this source's keys of `scene` to the ideal cell's values.
    fn switch_off(self, scene: &mut Scene) {
        match self {
            ErrorSource::Lens => scene.camera.distortion = [Finite(0.0); 4],
            ErrorSource::Mount => {
                scene.camera.tilt_deg = [Finite(0.0); 2];
                scene.recognizer.camera_model = VisionSystem::default().camera_model;
            }
            ErrorSource::Registration => {
                scene.registration = Registration::default();
                for z in &mut scene.zones {
                    z.led_a_error_mm = [Finite(0.0); 2];
                    z.led_b_error_mm = [Finite(0.0); 2];
                }
            }
            ErrorSource::Arm => scene.robot = RobotErrors::default(),
            ErrorSource::Grasp => scene.gripper = Gripper::default(),
            ErrorSource::Method => {
                scene.recognizer.method = RecognizerMethod::default();
                scene.recognizer.hole_angle = HoleAngle::default();
            }
            ErrorSource::Timing => scene.timing = CellTiming::default(),
        }
    }
}

impl std::fmt::Display for ErrorSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Scene {
    /// The scene with source `s` at the ideal cell's values, the others as they are.
    pub fn without_source(&self, s: ErrorSource) -> Scene {
        let mut scene = self.clone();
        s.switch_off(&mut scene);
        scene
    }

    /// The scene with every source but `s` at the ideal cell's values.
    pub fn with_only_source(&self, s: ErrorSource) -> Scene {
        let mut scene = self.clone();
        for other in ErrorSource::ALL.into_iter().filter(|&o| o != s) {
            other.switch_off(&mut scene);
        }
        scene
    }

    /// The scene with every source at the ideal cell's values.
    pub fn ideal(&self) -> Scene {
        let mut scene = self.clone();
        for s in ErrorSource::ALL {
            s.switch_off(&mut scene);
        }
        scene
    }

    /// The sources `self` has switched on.
    pub fn sources_on(&self) -> Vec<ErrorSource> {
        ErrorSource::ALL
            .into_iter()
            .filter(|s| s.is_on(self))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::NonNegative;

    #[test]
    fn the_default_cell_is_ideal() {
        assert!(Scene::default().sources_on().is_empty());
        assert_eq!(Scene::default().ideal(), Scene::default());
    }

    #[test]
    fn a_source_switched_on_is_seen_and_switched_off() {
        let mut s = Scene::default();
        s.zones[1].led_a_error_mm = [Finite(0.3), Finite(-0.2)];
        s.timing.motion_start_s = NonNegative(0.1);
        assert_eq!(
            s.sources_on(),
            vec![ErrorSource::Registration, ErrorSource::Timing]
        );
        assert_eq!(
            s.with_only_source(ErrorSource::Timing).sources_on(),
            vec![ErrorSource::Timing]
        );
        assert_eq!(
            s.without_source(ErrorSource::Timing).sources_on(),
            vec![ErrorSource::Registration]
        );
        for src in ErrorSource::ALL {
            assert_eq!(ErrorSource::from_name(src.name()), Some(src));
        }
    }
}
