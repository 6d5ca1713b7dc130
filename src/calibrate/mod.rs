//! Camera calibration (`twin calibrate`): a target (a checkerboard or an asymmetric dot
//! grid, in OpenCV's conventions) rendered at many poses through the cell's camera, or
//! photographed by a real one; its points detected to sub-pixel; the intrinsics and lens
//! distortion estimated by Zhang's method and Levenberg-Marquardt; the estimate written
//! as a `[recognizer.camera]` section that a scene includes, so that the recognizer
//! undistorts what it measures.
//!
//! The hand-eye calibration (`twin calibrate hand-eye`): each zone frame in the robot's
//! base, by a touch-up point fit ([`point_fit`], [`zone_frames`]) or by AX = XB
//! (Tsai-Lenz and Park-Martin, [`hand_eye`]), written to a file the scene's
//! `[registration]` names.
//!
//! Downstream of scene, render (it renders the target's views) and robot (the real arm
//! touches the marks); vision never imports it: the estimate reaches the recognizer as
//! data, through the scene.

pub mod detect;
pub mod error;
pub mod hand_eye;
pub mod pnp;
pub mod point_fit;
pub mod target;
pub mod views;
pub mod zhang;
pub mod zone_frames;

pub use error::CalibrationError;
pub use zhang::{CalibrationOptions, CameraEstimate, calibrate};

use crate::scene::{CalibratedCamera, Scene};

impl CameraEstimate {
    /// The estimate as a scene's `[recognizer.camera]` section.
    pub fn to_scene_camera(&self) -> CalibratedCamera {
        CalibratedCamera {
            image_size_px: self.image_size_px,
            fx_px: self.fx_px,
            fy_px: self.fy_px,
            cx_px: self.cx_px,
            cy_px: self.cy_px,
            distortion: self.k,
            rms_px: Some(self.rms_px),
            tilt_deg: None,
        }
    }

    /// The `[recognizer.camera]` section as TOML text, with a header saying what it is and
    /// how a scene takes it.
    pub fn to_toml(&self) -> String {
        let e = self;
        let s = &e.std_errors;
        let mut t = String::new();
        t.push_str(
            "# The camera as `twin calibrate camera` estimated it (Zhang's method, OpenCV's\n\
             # model; pixel centres at integers). Append this file to a scene\n\
             # (`cat camera.toml >> scene.toml`) and the recognizer undistorts the LED\n\
             # centres and the parts' centroids it measures (docs/calibration.md).\n",
        );
        t.push_str(&format!(
            "# RMS reprojection error {:.4} px over {} views. Standard errors: fx {:.3}, \
             fy {:.3}, cx {:.3}, cy {:.3} px; k1 {:.2e}, k2 {:.2e}, p1 {:.2e}, p2 {:.2e}, \
             k3 {:.2e}.\n",
            e.rms_px,
            e.poses.len(),
            s[0],
            s[1],
            s[2],
            s[3],
            s[4],
            s[5],
            s[6],
            s[7],
            s[8]
        ));
        t.push_str("[recognizer.camera]\n");
        t.push_str(&format!(
            "image_size_px = [{}, {}]\n",
            e.image_size_px[0], e.image_size_px[1]
        ));
        for (k, v) in [
            ("fx_px", e.fx_px),
            ("fy_px", e.fy_px),
            ("cx_px", e.cx_px),
            ("cy_px", e.cy_px),
        ] {
            t.push_str(&format!("{k} = {v:?}\n"));
        }
        t.push_str(&format!(
            "# k1, k2, p1, p2, k3\ndistortion = [{:?}, {:?}, {:?}, {:?}, {:?}]\n",
            e.k[0], e.k[1], e.k[2], e.k[3], e.k[4]
        ));
        t.push_str(&format!("rms_px = {:?}\n", e.rms_px));
        t
    }
}

/// `scene` with `estimate` as what its recognizer knows of the camera.
pub fn scene_with_estimate(scene: &Scene, estimate: &CameraEstimate) -> Scene {
    let mut s = scene.clone();
    s.recognizer.camera = Some(estimate.to_scene_camera());
    s
}
