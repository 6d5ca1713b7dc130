//! The dataset CSV reader; a dataset that loads writes CSV that reads back equal, as
//! `Dataset::to_csv_string` promises.

use twin::artmap::Dataset;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let Ok(text) = std::str::from_utf8(data) else {
            return;
        };
        if let Ok(set) = Dataset::from_csv_str(text) {
            let again = Dataset::from_csv_str(&set.to_csv_string());
            assert_eq!(
                again.as_ref(),
                Ok(&set),
                "a dataset does not survive to_csv_string"
            );
        }
    });
}
