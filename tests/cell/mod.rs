//! The distributed cell: the one calibration, the cycle, the protocol, `twin serve`.

mod calibration;
mod cycles;
mod model;
mod protocol;
mod protocol_tcp;
