//! The chapter's distributed cell (6.1): the vision system is a service that answers the
//! assembly controller's requests over a line protocol; the controller is its client.
//!
//! | piece | module |
//! |---|---|
//! | the wire format (`$SENDINF#1*4F`, `$INF#...`, `$ERR#...`) | [`protocol`] |
//! | the recognizer's settings for each zone of a cell, made once | [`calibration`] |
//! | the vision service: request line in, reply line out | [`service`] |
//! | the eye that recognises a frame: the built-in pipeline or a plug-in | [`eye`] |
//! | a recognizer plug-in: the user's program, fed a frame per line | [`plugin`] |
//! | the service on TCP (`twin serve`) | [`server`] |
//! | the controller's client: resends on a bad checksum or a timeout | [`client`] |
//! | where the service's frames come from: the rendered cell, or files | [`camera`], [`frames`] |
//! | the camera's X-Y positioning system with LED visual servoing | [`stage`] |
//!
//! The wire format is documented for people in `docs/protocol.md`.

#[cfg(feature = "sim")]
pub mod calibration;
#[cfg(feature = "sim")]
pub mod camera;
#[cfg(feature = "sim")]
pub mod client;
#[cfg(feature = "sim")]
pub mod error;
#[cfg(feature = "sim")]
pub mod eye;
#[cfg(feature = "sim")]
pub mod frames;
pub mod plugin;
pub mod protocol;
#[cfg(feature = "sim")]
pub mod server;
#[cfg(feature = "sim")]
pub mod service;
#[cfg(feature = "sim")]
pub mod stage;

#[cfg(feature = "sim")]
pub use error::CameraError;
#[cfg(feature = "sim")]
use image::GrayImage;

#[cfg(feature = "sim")]
/// Where the vision service gets its frames: a camera that can be sent to a zone.
///
/// `Send` so that one source can serve many connections from behind a lock.
pub trait FrameSource: Send {
    /// Moves the camera to `zone` (1 or 2) and grabs one frame there.
    fn acquire(&mut self, zone: u8) -> Result<GrayImage, CameraError>;
}

#[cfg(feature = "sim")]
/// A borrowed source serves as well: the cell lends its camera to the service and reads
/// the camera's records between requests.
impl<T: FrameSource + ?Sized> FrameSource for &mut T {
    fn acquire(&mut self, zone: u8) -> Result<GrayImage, CameraError> {
        (**self).acquire(zone)
    }
}
