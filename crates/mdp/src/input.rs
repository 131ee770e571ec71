//! Reading the text files of a task (the task file, a map, a model in RON, DRN or PRISM
//! form, demonstrations): only regular files, at most [`MAX_INPUT_BYTES`] bytes, UTF-8,
//! with a byte-order mark at the start skipped. A FIFO, a device (`/dev/urandom`) or a
//! directory is refused before anything is read, so no input can make a run read
//! without bound.

use crate::MdpError;
use std::io::Read as _;
use std::path::Path;

/// Largest input file read: 128 MiB (a 1024×1024 map is 1 MiB; the largest model
/// [`crate::limits::MAX_STATES`] allows fits many times over).
pub const MAX_INPUT_BYTES: u64 = 128 << 20;

/// What kind of file `meta` describes, when it is not a regular file.
fn not_regular(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// Checks the kind and size of the file `meta` describes.
fn check(path: &Path, meta: &std::fs::Metadata) -> Result<(), MdpError> {
    if let Some(kind) = not_regular(meta) {
        return Err(MdpError::NotRegularFile { path: path.to_path_buf(), kind: kind.into() });
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(MdpError::FileTooLarge {
            path: path.to_path_buf(),
            bytes: meta.len(),
            limit: MAX_INPUT_BYTES,
        });
    }
    Ok(())
}

/// Reads the text file `path` (see the module documentation).
pub fn read_text(path: &Path) -> Result<String, MdpError> {
    let io = |source| MdpError::Io { path: path.to_path_buf(), source };
    // Checked before opening (opening a FIFO waits for a writer), and again on the file
    // opened, in case the path changed in between.
    check(path, &std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    check(path, &meta)?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        // The file grew after it was measured.
        return Err(MdpError::FileTooLarge {
            path: path.to_path_buf(),
            bytes: bytes.len() as u64,
            limit: MAX_INPUT_BYTES,
        });
    }
    let mut text = String::from_utf8(bytes).map_err(|e| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {}); save the file as UTF-8",
                e.utf8_error().valid_up_to()
            ),
        ))
    })?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_byte_order_mark_is_skipped_and_bad_utf8_named() {
        let dir = std::env::temp_dir().join(format!("mdp-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bom.txt");
        std::fs::write(&p, "\u{feff}B..\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "B..\n");
        std::fs::write(&p, b"ab\xffcd").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(e.contains("not UTF-8 text (invalid byte at offset 2)"), "{e}");
        let e = read_text(&dir).unwrap_err().to_string();
        assert!(e.contains("is a directory, not a regular file"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_before_reading() {
        let e = read_text(Path::new("/dev/urandom")).unwrap_err().to_string();
        assert!(e.contains("/dev/urandom") && e.contains("a character device"), "{e}");
    }
}
