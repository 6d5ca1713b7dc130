//! Frames from files, for the vision service on a real cell (`twin serve --frames DIR`):
//! whatever writes the camera's images into a folder is the camera.

use super::{CameraError, FrameSource};
use image::GrayImage;
use std::path::{Path, PathBuf};

/// A frame source over a folder: the files whose names start with `zone1` or `zone2` and
/// end in `.png` or `.pgm` (any case) are the frames of that zone, served in name order
/// (byte order of the file names) and from the first again after the last. The folder is
/// listed once, when it is opened; each file is read when its turn comes, so a camera may
/// overwrite a file in place and the next request sees the new frame.
pub struct FileFrames {
    dir: PathBuf,
    zones: [Vec<PathBuf>; 2],
    next: [usize; 2],
}

impl FileFrames {
    /// Lists the frames of `dir`; an error if the folder cannot be read or holds no
    /// frame of either zone.
    pub fn open(dir: &Path) -> Result<FileFrames, CameraError> {
        let unreadable = |e: std::io::Error| CameraError::Folder {
            dir: dir.to_path_buf(),
            what: format!("cannot read the frames folder: {e}"),
        };
        let entries = std::fs::read_dir(dir).map_err(unreadable)?;
        let mut zones: [Vec<PathBuf>; 2] = [Vec::new(), Vec::new()];
        for entry in entries {
            let entry = entry.map_err(unreadable)?;
            let name = entry.file_name();
            let Some(name) = name.to_str() else { continue };
            let ext_ok = Path::new(name)
                .extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("pgm"));
            if !ext_ok {
                continue;
            }
            let zone = if name.starts_with("zone1") {
                0
            } else if name.starts_with("zone2") {
                1
            } else {
                continue;
            };
            zones[zone].push(entry.path());
        }
        for z in &mut zones {
            z.sort_by(|a, b| a.file_name().cmp(&b.file_name()));
        }
        if zones.iter().all(Vec::is_empty) {
            return Err(CameraError::Folder {
                dir: dir.to_path_buf(),
                what: "no frames (files named zone1*.png, zone1*.pgm, zone2*.png or zone2*.pgm)"
                    .into(),
            });
        }
        Ok(FileFrames {
            dir: dir.to_path_buf(),
            zones,
            next: [0, 0],
        })
    }

    /// The frame files of `zone` (1 or 2), in the order they are served.
    pub fn files(&self, zone: u8) -> &[PathBuf] {
        match zone {
            1 | 2 => &self.zones[usize::from(zone - 1)],
            _ => &[],
        }
    }
}

impl FrameSource for FileFrames {
    fn acquire(&mut self, zone: u8) -> Result<GrayImage, CameraError> {
        if !(1..=2).contains(&zone) {
            return Err(CameraError::NoZone(zone));
        }
        let i = usize::from(zone - 1);
        let files = &self.zones[i];
        if files.is_empty() {
            return Err(CameraError::Folder {
                dir: self.dir.clone(),
                what: format!(
                    "no frame of zone {zone} (no file whose name starts with zone{zone} and \
                     ends in .png or .pgm)"
                ),
            });
        }
        let path = &files[self.next[i] % files.len()];
        self.next[i] = (self.next[i] + 1) % files.len();
        crate::io::frame::load(path).map_err(|source| CameraError::File {
            path: path.clone(),
            source,
        })
    }
}
