//! The library's file I/O, in one place: frames read from PNG or PGM files ([`frame`]),
//! and every output written beside its final name, then renamed into place ([`output`]).

pub mod frame;
pub mod output;
