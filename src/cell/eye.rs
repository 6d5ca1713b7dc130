//! The cell's eye: what turns a frame into the parts the vision service reports. The
//! built-in one is the chapter's pipeline ([`crate::vision`]) with a classifier; a
//! plug-in ([`super::plugin`]) is a program of the user's, handed each frame.

use super::plugin::{PluginEye, PluginSpec};
use crate::vision::{self, Calibration, Classifier, Recognition};
use image::GrayImage;
use std::sync::Arc;

/// Recognises the parts in one frame of a zone; an error is the reason the frame got no
/// answer, which the service sends as its `VISION` error.
pub trait Recognizer: Send {
    /// The recognition of `frame`, taken in `zone` (1 or 2) under `calibration`.
    fn recognize(
        &mut self,
        zone: u8,
        frame: &GrayImage,
        calibration: &Calibration,
    ) -> Result<Recognition, String>;
}

/// A borrowed eye serves as well: the cell lends its eye, kept from cycle to cycle, to
/// each cycle's service.
impl<T: Recognizer + ?Sized> Recognizer for &mut T {
    fn recognize(
        &mut self,
        zone: u8,
        frame: &GrayImage,
        calibration: &Calibration,
    ) -> Result<Recognition, String> {
        (**self).recognize(zone, frame, calibration)
    }
}

/// The chapter's pipeline in process, naming the parts with a classifier.
#[derive(Clone)]
pub struct BuiltInEye(pub Arc<dyn Classifier + Send + Sync>);

impl Recognizer for BuiltInEye {
    fn recognize(
        &mut self,
        _zone: u8,
        frame: &GrayImage,
        calibration: &Calibration,
    ) -> Result<Recognition, String> {
        Ok(vision::recognize_with(frame, calibration, &*self.0))
    }
}

/// Which eye a batch's cells have: each job makes its own from this.
#[derive(Clone)]
pub enum Eye {
    /// The built-in pipeline with this classifier.
    BuiltIn(Arc<dyn Classifier + Send + Sync>),
    /// A plug-in, one process per job, started on its first frame.
    Plugin(Arc<PluginSpec>),
}

impl Eye {
    /// A job's own eye.
    pub fn open(&self) -> CellEye {
        match self {
            Eye::BuiltIn(c) => CellEye::BuiltIn(BuiltInEye(c.clone())),
            Eye::Plugin(spec) => CellEye::Plugin(PluginEye::new(spec.clone())),
        }
    }
}

/// One job's eye, kept from cycle to cycle (a plug-in's process with it).
pub enum CellEye {
    /// The built-in pipeline.
    BuiltIn(BuiltInEye),
    /// A plug-in's process.
    Plugin(PluginEye),
}

impl Recognizer for CellEye {
    fn recognize(
        &mut self,
        zone: u8,
        frame: &GrayImage,
        calibration: &Calibration,
    ) -> Result<Recognition, String> {
        match self {
            CellEye::BuiltIn(e) => e.recognize(zone, frame, calibration),
            CellEye::Plugin(e) => e.recognize(zone, frame, calibration),
        }
    }
}
