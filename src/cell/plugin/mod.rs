//! A recognizer plug-in: the user's own eye, a program the cell starts once per job and
//! keeps, handed each frame as a PNG path on one JSON line and answering with the
//! frames-and-poses object on one line (`docs/recognizer-plugin.md`).
//!
//! | piece | module |
//! |---|---|
//! | the request and reply lines, and the reply read back into a recognition | [`wire`] |
//! | the process: started, fed, timed out, killed and restarted | [`process`] |

#[cfg(feature = "sim")]
pub mod process;
pub mod wire;

#[cfg(feature = "sim")]
pub use process::{PluginError, PluginEye, PluginSpec};
