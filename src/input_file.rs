//! Reading an input file whole (an OBJ model, a material library, a scene file, a
//! texture, a stored PNG) without hanging on a stream that never ends: [`read`].
//!
//! A regular file is read at its size, the buffer reserved first, so a file larger
//! than the process may allocate is an error that says so, not an abort. Anything else
//! that opens (a pipe, `/dev/stdin`, a character device) is read as a stream up to
//! [`MAX_STREAM`] bytes: past that the read stops with an error, so an endless device
//! such as `/dev/zero` is refused after a fraction of a second instead of filling the
//! memory. A named pipe blocks until a writer opens it and ends when the writer closes
//! it, as for any reader of a pipe.

use std::io::{self, Read};
use std::path::Path;

/// The most bytes read from an input that is not a regular file (256 MiB): a model
/// that large is best given as a file.
const MAX_STREAM: u64 = 256 << 20;

/// The bytes of the input at `path`: a regular file whole, any other input (a pipe, a
/// device) up to [`MAX_STREAM`] bytes. Errors are [`io::Error`]s whose message says
/// what went wrong (the caller names the file):
/// - a directory: [`io::ErrorKind::IsADirectory`];
/// - a stream longer than [`MAX_STREAM`]: [`io::ErrorKind::InvalidData`];
/// - a file larger than the memory the process may take: [`io::ErrorKind::OutOfMemory`].
pub(crate) fn read(path: &Path) -> io::Result<Vec<u8>> {
    // A directory is refused before it is opened (opening one for reading succeeds on
    // Unix, and the read fails with a less telling error).
    if std::fs::metadata(path)?.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            "it is a directory, not a file",
        ));
    }
    let mut file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if meta.is_file() {
        let len = meta.len();
        let mut bytes = Vec::new();
        usize::try_from(len)
            .ok()
            .and_then(|n| bytes.try_reserve_exact(n).ok())
            .ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::OutOfMemory,
                    format!("the file is {len} bytes, more than this process can allocate"),
                )
            })?;
        file.read_to_end(&mut bytes)?;
        return Ok(bytes);
    }
    let mut bytes = Vec::new();
    file.take(MAX_STREAM + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_STREAM {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "not a regular file, and it went on past {} MiB (an endless device such as /dev/zero?); \
                 give a larger input as a file",
                MAX_STREAM >> 20
            ),
        ));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("input-file-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_regular_file_is_read_whole() {
        let dir = scratch("regular");
        let data: Vec<u8> = (0..100_000u32).map(|k| (k % 251) as u8).collect();
        std::fs::write(dir.join("f"), &data).unwrap();
        assert_eq!(read(&dir.join("f")).unwrap(), data);
        std::fs::write(dir.join("empty"), b"").unwrap();
        assert!(read(&dir.join("empty")).unwrap().is_empty());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_missing_file_and_a_directory_are_errors_that_say_so() {
        let dir = scratch("missing");
        let e = read(&dir.join("nope")).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::NotFound);
        let e = read(&dir).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::IsADirectory);
        assert!(e.to_string().contains("directory"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// `/dev/zero` never ends: the read stops after `MAX_STREAM` bytes with an error
    /// naming the limit (it used to read until the memory ran out).
    #[cfg(target_os = "linux")]
    #[test]
    fn an_endless_device_is_refused_past_the_stream_limit() {
        let e = read(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("256 MiB"), "{e}");
        // A device that ends at once is an empty input.
        assert!(read(Path::new("/dev/null")).unwrap().is_empty());
    }

    /// A named pipe is read until its writer closes it (here a thread writes a short
    /// model); skipped where `mkfifo` cannot make one.
    #[cfg(unix)]
    #[test]
    fn a_named_pipe_is_read_until_its_writer_closes_it() {
        let dir = scratch("fifo");
        let fifo = dir.join("model.obj");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !matches!(made, Ok(s) if s.success()) {
            eprintln!("skipped: mkfifo could not make a named pipe");
            return;
        }
        let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let writer = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::write(fifo, text))
        };
        assert_eq!(read(&fifo).unwrap(), text);
        writer.join().unwrap().unwrap();
        std::fs::remove_dir_all(&dir).ok();
    }
}
