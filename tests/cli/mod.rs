//! The command line as a whole.

mod broken_pipe;
