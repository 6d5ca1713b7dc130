//! The physics of the cell: settling, the belt, the round hole.

mod round_hole_against_convex_sectors;
mod settling;
