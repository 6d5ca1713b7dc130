//! Training sets: `twin dataset`, its files and the COCO annotations.

mod cli;
