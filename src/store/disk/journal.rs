//! An append-only journal of checksummed records, and atomic snapshot files:
//! the on-disk half of a durable session.
//!
//! A record is framed as `len: u32 LE | crc: u32 LE | payload`, where `crc` is
//! CRC-32 (IEEE, `crc32fast`) over the length bytes and the payload, so a
//! flipped bit anywhere is caught. A write that a power cut
//! tore leaves a last record that is short or fails its checksum; [`scan`]
//! tells that apart from damage in the middle of the file, which has good
//! bytes after it. A snapshot is one framed record written to a temporary
//! file, flushed, and renamed over the old one (then the directory flushed),
//! so a snapshot is either the old one or the new one, never half of each.
//!
//! Plain files, one directory per session, rather than an embedded store: a
//! damaged session is one directory, and the others never share its fate.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::Path;

/// When appended records reach the disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FsyncPolicy {
    /// Flushed (`fdatasync`) before each change is acknowledged: nothing
    /// acknowledged is lost, even to a power cut.
    #[default]
    Always,
    /// Flushed by a background task at a fixed interval: a power cut loses at
    /// most that interval; a crash of the process alone loses nothing.
    Interval,
    /// Left to the operating system.
    Never,
}

/// Largest record accepted, bytes: a length beyond it is damage.
pub const MAX_RECORD: usize = 1 << 30;

const HEADER: usize = 8;

/// A record framed for the file.
pub fn frame(payload: &[u8]) -> Vec<u8> {
    let len = u32::try_from(payload.len()).expect("records are below MAX_RECORD");
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&checksum(&len.to_le_bytes(), payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

fn checksum(len: &[u8], payload: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(len);
    h.update(payload);
    h.finalize()
}

/// What reading a journal's bytes found.
#[derive(Debug, PartialEq, Eq)]
pub struct Scan<'a> {
    /// The good records, in order.
    pub records: Vec<&'a [u8]>,
    /// Bytes of good records from the start.
    pub good_len: usize,
    /// The first bad record, if any.
    pub fault: Option<Fault>,
}

/// A record that failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fault {
    /// Its byte offset.
    pub offset: usize,
    /// Whether it is a torn last write (safe to drop) rather than damage
    /// with good bytes after it.
    pub torn: bool,
}

/// Reads framed records until the end or the first bad one.
pub fn scan(bytes: &[u8]) -> Scan<'_> {
    let mut records = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let rest = &bytes[at..];
        let torn_here = || Fault {
            offset: at,
            torn: true,
        };
        if rest.len() < HEADER {
            return Scan {
                records,
                good_len: at,
                fault: Some(torn_here()),
            };
        }
        if let Some(end) = frame_at(rest) {
            records.push(&rest[HEADER..end]);
            at += end;
            continue;
        }
        // Torn only if no good record follows: a cut write is the last thing
        // in the file (zeros a file system leaves after a cut included). A
        // damaged length in the middle also looks like a record running past
        // the end, so the rest is searched before anything is called torn.
        let torn = !(1..rest.len()).any(|k| frame_at(&rest[k..]).is_some());
        return Scan {
            records,
            good_len: at,
            fault: Some(Fault { offset: at, torn }),
        };
    }
    Scan {
        records,
        good_len: at,
        fault: None,
    }
}

/// The end of the good frame at the start of `bytes`, if there is one.
/// Cheap to reject: a length that does not fit is refused before any
/// checksum (text read as a length is far larger than any file here).
fn frame_at(bytes: &[u8]) -> Option<usize> {
    if bytes.len() < HEADER {
        return None;
    }
    let len = u32::from_le_bytes(bytes[..4].try_into().expect("4 bytes")) as usize;
    let end = HEADER.checked_add(len)?;
    if len == 0 || len > MAX_RECORD || end > bytes.len() {
        return None;
    }
    let crc = u32::from_le_bytes(bytes[4..8].try_into().expect("4 bytes"));
    (checksum(&bytes[..4], &bytes[HEADER..end]) == crc).then_some(end)
}

/// An open journal file, appended to at its end.
#[derive(Debug)]
pub struct Journal {
    file: File,
    len: u64,
}

impl Journal {
    /// Opens (creating if need be) the journal at `path`, cut to `len` bytes:
    /// the good prefix a [`scan`] found, so a torn tail is dropped.
    pub fn open(path: &Path, len: u64) -> io::Result<Journal> {
        let file = private(
            OpenOptions::new()
                .create(true)
                .truncate(false)
                .read(true)
                .write(true),
        )
        .open(path)?;
        owner_only(&file)?;
        if file.metadata()?.len() != len {
            file.set_len(len)?;
            file.sync_all()?;
        }
        Ok(Journal { file, len })
    }

    /// Appends records in one write; flushes them first when `policy` is
    /// [`FsyncPolicy::Always`]. On failure the file is cut back to where it
    /// was, so a failed append leaves no partial record behind.
    pub fn append(&mut self, payloads: &[Vec<u8>], policy: FsyncPolicy) -> io::Result<()> {
        let mut bytes = Vec::new();
        for p in payloads {
            if p.len() > MAX_RECORD {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidInput,
                    "a journal record above 1 GiB",
                ));
            }
            bytes.extend_from_slice(&frame(p));
        }
        let written = self.write_at_end(&bytes).and_then(|()| match policy {
            FsyncPolicy::Always => self.file.sync_data(),
            _ => Ok(()),
        });
        match written {
            Ok(()) => {
                self.len += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = self.file.set_len(self.len);
                Err(e)
            }
        }
    }

    fn write_at_end(&mut self, bytes: &[u8]) -> io::Result<()> {
        use std::io::Seek;
        self.file.seek(io::SeekFrom::Start(self.len))?;
        self.file.write_all(bytes)
    }

    /// Flushes what was appended.
    pub fn sync(&self) -> io::Result<()> {
        self.file.sync_data()
    }

    /// Empties the journal (after a snapshot holds everything in it).
    pub fn reset(&mut self) -> io::Result<()> {
        self.file.set_len(0)?;
        // Emptied whether or not the flush below succeeds: the next append
        // must start at 0, not leave a gap.
        self.len = 0;
        self.file.sync_all()
    }

    /// Bytes held.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether it holds no record.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Writes `payload` as one framed record to `path` atomically: a temporary
/// file, flushed, renamed over `path`, and the directory flushed.
pub fn write_snapshot(path: &Path, payload: &[u8]) -> io::Result<()> {
    if payload.len() > MAX_RECORD {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            "a snapshot above 1 GiB: the journal keeps growing instead",
        ));
    }
    let tmp = path.with_extension("tmp");
    {
        let mut f = create_private(&tmp)?;
        f.write_all(&frame(payload))?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)?;
    sync_dir(path.parent().unwrap_or(Path::new(".")))
}

/// Reads a snapshot written by [`write_snapshot`]: `Ok(None)` when there is
/// none, an error when it is damaged.
pub fn read_snapshot(path: &Path) -> io::Result<Option<Vec<u8>>> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let scan = scan(&bytes);
    match (scan.records.as_slice(), scan.fault) {
        ([one], None) => Ok(Some(one.to_vec())),
        _ => Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("{} fails its checksum", path.display()),
        )),
    }
}

/// Files are created readable by their owner alone (0600), directories
/// 0700: journals hold prompts and site geometry. The mode given at
/// creation is narrowed by the umask only; it is set again explicitly
/// (`fchmod`, which the umask does not touch), so it holds whatever the umask
/// and on files that exist already.
const FILE_MODE: u32 = 0o600;
const DIR_MODE: u32 = 0o700;

fn private(options: &mut OpenOptions) -> &mut OpenOptions {
    use std::os::unix::fs::OpenOptionsExt;
    options.mode(FILE_MODE)
}

fn owner_only(file: &File) -> io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    file.set_permissions(std::fs::Permissions::from_mode(FILE_MODE))
}

/// Creates (or empties) the file at `path`, readable by its owner alone.
pub fn create_private(path: &Path) -> io::Result<File> {
    let file = private(OpenOptions::new().write(true).create(true).truncate(true)).open(path)?;
    owner_only(&file)?;
    Ok(file)
}

/// Writes `bytes` to a new file at `path`, readable by its owner alone.
pub fn write_private(path: &Path, bytes: &[u8]) -> io::Result<()> {
    create_private(path)?.write_all(bytes)
}

/// Creates `dir` and its missing parents, and makes `dir` its owner's alone
/// (0700), whether it was just made or was there already.
pub fn create_private_dir_all(dir: &Path) -> io::Result<()> {
    make_dir(dir, true)
}

/// Creates `dir`, its owner's alone (0700); an error if it exists.
pub fn create_private_dir(dir: &Path) -> io::Result<()> {
    make_dir(dir, false)
}

fn make_dir(dir: &Path, recursive: bool) -> io::Result<()> {
    use std::os::unix::fs::{DirBuilderExt, PermissionsExt};
    std::fs::DirBuilder::new()
        .recursive(recursive)
        .mode(DIR_MODE)
        .create(dir)?;
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(DIR_MODE))
}

/// Flushes a directory's entries (a new or renamed file in it).
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn framed(records: &[&[u8]]) -> Vec<u8> {
        records.iter().flat_map(|r| frame(r)).collect()
    }

    #[test]
    fn records_read_back_and_every_cut_is_a_torn_tail() {
        let bytes = framed(&[b"one", b"two", b"three"]);
        let s = scan(&bytes);
        assert_eq!(s.records, vec![&b"one"[..], b"two", b"three"]);
        assert_eq!((s.good_len, s.fault), (bytes.len(), None));
        let third = 2 * HEADER + 6;
        for cut in third + 1..bytes.len() {
            let s = scan(&bytes[..cut]);
            assert_eq!(s.records.len(), 2, "cut at {cut}");
            assert_eq!(
                s.fault,
                Some(Fault {
                    offset: third,
                    torn: true
                })
            );
        }
        // Zeros after the last good record, as a file system may leave.
        let mut zeroed = framed(&[b"one"]);
        zeroed.extend([0u8; 64]);
        assert!(scan(&zeroed).fault.unwrap().torn);
    }

    #[test]
    fn damage_with_good_bytes_after_it_is_not_a_torn_tail() {
        let mut bytes = framed(&[b"one", b"two", b"three"]);
        bytes[HEADER + 3 + HEADER] ^= 0x20; // a bit of "two"
        let s = scan(&bytes);
        assert_eq!(s.records, vec![&b"one"[..]]);
        assert_eq!(
            s.fault,
            Some(Fault {
                offset: HEADER + 3,
                torn: false
            })
        );
        // The last record damaged in place is torn: nothing good follows.
        let mut last = framed(&[b"one", b"two"]);
        let n = last.len();
        last[n - 1] ^= 1;
        assert!(scan(&last).fault.unwrap().torn);
        // A length damaged in the middle, so that the record seems to run
        // past the end: the good records after it make it damage, not a tear.
        for len in [0xffff_u32, u32::MAX] {
            let mut bytes = framed(&[b"one", b"two", b"three"]);
            bytes[HEADER + 3..HEADER + 7].copy_from_slice(&len.to_le_bytes());
            assert_eq!(
                scan(&bytes).fault,
                Some(Fault {
                    offset: HEADER + 3,
                    torn: false
                }),
                "length {len}"
            );
        }
    }

    #[test]
    fn a_journal_appends_cuts_torn_tails_and_snapshots_are_atomic() {
        let dir = std::env::temp_dir().join(format!("twinpath-journal-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("journal.log");
        let mut j = Journal::open(&path, 0).unwrap();
        j.append(&[b"a".to_vec(), b"bb".to_vec()], FsyncPolicy::Always)
            .unwrap();
        let full = j.len();
        drop(j);
        // A torn append: half a record at the end.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(&frame(b"ccc")[..5]).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let s = scan(&bytes);
        assert_eq!(s.records.len(), 2);
        let mut j = Journal::open(&path, s.good_len as u64).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), full);
        j.append(&[b"d".to_vec()], FsyncPolicy::Never).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(scan(&bytes).records, vec![&b"a"[..], b"bb", b"d"]);
        j.reset().unwrap();
        assert!(j.is_empty() && std::fs::read(&path).unwrap().is_empty());

        let snap = dir.join("snapshot");
        assert_eq!(read_snapshot(&snap).unwrap(), None);
        write_snapshot(&snap, b"state 1").unwrap();
        write_snapshot(&snap, b"state 2").unwrap();
        assert_eq!(read_snapshot(&snap).unwrap().unwrap(), b"state 2");
        let mut bad = std::fs::read(&snap).unwrap();
        bad[HEADER] ^= 1;
        std::fs::write(&snap, bad).unwrap();
        assert!(read_snapshot(&snap).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
