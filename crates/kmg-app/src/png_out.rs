//! The PNG writer of screenshots and Export picture.

use std::path::{Path, PathBuf};

/// Why a PNG was not written (nothing is left at the path, nor a temporary file).
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    /// The image is larger than a PNG holds.
    #[error("the image is {0} × {1} pixels: too large for a PNG")]
    TooLarge(usize, usize),
    /// The file could not be created, written or renamed.
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// The encoder refused.
    #[error("PNG encoder: {0}")]
    Encode(#[from] png::EncodingError),
}

/// Writes `image` as an RGBA PNG, through a temporary file in the same folder and a rename.
pub fn save_png(path: &Path, image: &egui::ColorImage) -> Result<(), PngError> {
    let [w, h] = image.size;
    let (Ok(w32), Ok(h32)) = (u32::try_from(w), u32::try_from(h)) else {
        return Err(PngError::TooLarge(w, h));
    };
    let mut bytes = Vec::with_capacity(w * h * 4);
    for c in &image.pixels {
        bytes.extend_from_slice(&c.to_srgba_unmultiplied());
    }
    let tmp: PathBuf = {
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".tmp");
        path.with_file_name(name)
    };
    let write = || -> Result<(), PngError> {
        let file = std::fs::File::create(&tmp)?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w32, h32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&bytes)?;
        writer.finish()?;
        std::fs::rename(&tmp, path)?;
        Ok(())
    };
    let r = write();
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_png_is_written_and_read_back_and_a_missing_folder_is_an_io_error() {
        let dir = std::env::temp_dir().join(format!("kmg-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.png");
        let mut img = egui::ColorImage::filled([3, 2], egui::Color32::from_rgb(10, 20, 30));
        img.pixels[1] = egui::Color32::from_rgb(200, 0, 0);
        save_png(&path, &img).unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        assert_eq!(&buf[4..8], &[200, 0, 0, 255]);
        let bad = dir.join("no such folder").join("b.png");
        assert!(matches!(save_png(&bad, &img), Err(PngError::Io(_))));
        assert!(!bad.with_file_name("b.png.tmp").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
