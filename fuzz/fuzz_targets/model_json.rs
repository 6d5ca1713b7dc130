//! The model reader, both as plain data and as a network; a model that loads saves to
//! text that loads back to the same model (the file format's promise).

use twin::artmap::{FuzzyArtmap, Model};

fn main() {
    afl::fuzz!(|data: &[u8]| {
        let Ok(text) = std::str::from_utf8(data) else {
            return;
        };
        if let Ok(model) = Model::from_json_str(text) {
            let again = Model::from_json_str(&model.to_json_string());
            assert_eq!(
                again.as_ref(),
                Ok(&model),
                "a model does not survive saving"
            );
        }
        if let Ok(net) = FuzzyArtmap::from_json_str(text) {
            let again = FuzzyArtmap::from_json_str(&net.to_json_string())
                .expect("a saved network does not load");
            assert_eq!(
                again.to_model(),
                net.to_model(),
                "a network does not survive saving"
            );
        }
    });
}
