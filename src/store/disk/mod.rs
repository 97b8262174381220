//! Sessions on disk: each session a directory holding a journal of its
//! changes and, once it grows, a snapshot that the journal continues.
//!
//! ```text
//! DATA_DIR/sessions/<id>/journal.log   framed records (crate::store::disk::journal)
//! DATA_DIR/sessions/<id>/snapshot      one framed record: the whole session
//! ```
//!
//! Every record carries a sequence number; a snapshot names the last one it
//! holds, so a crash between writing a snapshot and emptying the journal
//! replays nothing twice. Replay rebuilds the history first and the twin
//! once at the end, so a long history restarts in one pass.

use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::idempotency::{self, Remembered};
use super::observation::{SiteIds, Stored};
use super::session::{Checked, Session};
use super::settings::{Settings, SettingsPatch};
use crate::formats::native;
use crate::site::basemap::{BaseMap, BaseMapDoc};
use crate::site::{Site, SiteLimits};
use journal::{FsyncPolicy, Journal};

pub mod journal;

/// A site as the journal keeps it: native JSON, and a base map beside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiteDoc {
    /// [`native::write`] of the site.
    pub native: serde_json::Value,
    /// Its base map, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseMapDoc>,
}

impl SiteDoc {
    /// The document of `site`.
    pub fn of(site: &Site) -> SiteDoc {
        SiteDoc {
            native: native::write(site),
            base: site.base().map(BaseMap::to_doc),
        }
    }

    /// The site back. It was valid when accepted; limits may have changed
    /// since, so none but the site rules apply.
    pub fn build(&self) -> Result<Site, String> {
        let mut draft = native::draft(self.native.clone()).map_err(|e| e.to_string())?;
        draft.base = self
            .base
            .as_ref()
            .map(BaseMap::from_doc)
            .transpose()
            .map_err(|e| e.to_string())?;
        let unlimited = SiteLimits {
            max_cells: usize::MAX,
            max_obstacles: usize::MAX,
        };
        Site::build(draft, &unlimited).map_err(|e| e.to_string())
    }
}

/// One state change of a session, as journaled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "change", rename_all = "snake_case")]
pub enum Change {
    /// The session was created (with its site, if it came with one: one
    /// record, so a torn write never leaves half a creation).
    Created {
        /// Display name.
        name: Option<String>,
        /// Its settings, as a patch of the defaults (checked again on load).
        settings: Box<SettingsPatch>,
        /// RFC 3339.
        created_at: String,
        /// The site it was created with.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        site: Option<Box<SiteDoc>>,
    },
    /// A site was set.
    Site {
        /// The site.
        site: Box<SiteDoc>,
    },
    /// An observation was fused.
    Observed(Box<Stored>),
    /// An observation was retracted.
    Retracted {
        /// Its id.
        id: u64,
    },
    /// The session was deleted. Only a replicated log records it: a file
    /// journal's session is deleted with its directory.
    Deleted,
    /// The session expired, idle (a replicated log's record of it, decided
    /// once for every replica).
    Expired,
}

impl Change {
    /// The creation of `session` at `created_at`, with its site if it has one.
    pub fn created(session: &Session, created_at: &str) -> Change {
        Change::Created {
            name: session.name.clone(),
            settings: Box::new(SettingsPatch::of(&session.settings)),
            created_at: created_at.to_string(),
            site: session.twin().map(|t| Box::new(SiteDoc::of(t.site()))),
        }
    }

    /// How a checked change is journaled.
    pub fn of(checked: &Checked) -> Change {
        match checked {
            Checked::Observe(o) => Change::Observed(Box::new(Stored::of(o))),
            Checked::Retract(id) => Change::Retracted { id: *id },
            Checked::Site(twin) => Change::Site {
                site: Box::new(SiteDoc::of(twin.site())),
            },
        }
    }
}

/// A journal record: a change, numbered, with the answer to remember for an
/// idempotency key when the request had one.
#[derive(Debug, Serialize, Deserialize)]
struct Record {
    seq: u64,
    #[serde(flatten)]
    change: Change,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    remember: Option<Remembered>,
}

/// A whole session at one sequence number: a snapshot file, or a
/// replicated log's snapshot.
#[derive(Debug, Serialize, Deserialize)]
pub struct Snapshot {
    /// The last change it holds.
    pub seq: u64,
    name: Option<String>,
    settings: SettingsPatch,
    created_at: String,
    site: Option<SiteDoc>,
    observations: Vec<Stored>,
    next_observation: u64,
    remembered: Vec<Remembered>,
    create_answer: Option<Remembered>,
}

impl Snapshot {
    /// `session`, created at `created_at`, as of change `seq`, with the
    /// answers its keys remember and the answer that created it.
    pub fn of(
        seq: u64,
        created_at: &str,
        session: &Session,
        remembered: Vec<Remembered>,
        create_answer: Option<Remembered>,
    ) -> Snapshot {
        Snapshot {
            seq,
            name: session.name.clone(),
            settings: SettingsPatch::of(&session.settings),
            created_at: created_at.to_string(),
            site: session.twin().map(|t| SiteDoc::of(t.site())),
            observations: session.observations().iter().map(Stored::of).collect(),
            next_observation: session.next_observation(),
            remembered,
            create_answer,
        }
    }
}

/// A session rebuilt from a snapshot or a log: what [`Replay`] gives.
pub struct Restored {
    /// The state, its twin built.
    pub session: Session,
    /// RFC 3339 creation time.
    pub created_at: String,
    /// The last change it holds.
    pub seq: u64,
    /// Answers to remember for its keys.
    pub remembered: Vec<Remembered>,
    /// The answer to the creating request, if it had a key.
    pub create_answer: Option<Remembered>,
}

/// Rebuilds a session from `snapshot` then `changes` (each numbered, with
/// the answer it remembers), at `now_ms`: the history first, the twin once
/// at the end. A change numbered at or below one already held is skipped.
pub fn restore(
    snapshot: Option<Snapshot>,
    changes: impl IntoIterator<Item = (u64, Change, Option<Remembered>)>,
    now_ms: u64,
) -> Result<Restored, String> {
    let mut replay = Replay::from(snapshot)?;
    for (seq, change, remember) in changes {
        replay.apply(Record {
            seq,
            change,
            remember,
        })?;
    }
    replay.finish(now_ms)
}

/// Applies a change another replica made to a live `session` at `now_ms`
/// (its check was made there, on the same state): what it did, or why it
/// cannot be applied. Creation and removal are the caller's.
pub fn apply(session: &mut Session, change: Change, now_ms: u64) -> Result<super::Applied, String> {
    use super::Applied;
    Ok(match change {
        Change::Observed(o) => {
            let id = session.commit_stored(*o)?.id;
            session.age(now_ms);
            Applied::Observed(id)
        }
        Change::Retracted { id } => {
            session.retract(id, now_ms).map_err(|e| e.to_string())?;
            Applied::Retracted(id)
        }
        Change::Site { site } => {
            let site = site.build()?;
            let dropped = session.dropped_by(&site);
            Applied::Site {
                replayed: session.set_site(site, now_ms),
                dropped,
            }
        }
        Change::Created { .. } | Change::Deleted | Change::Expired => {
            return Err("a creation or removal is not applied to a live session".into());
        }
    })
}

/// The obstacle ids of a journaled site, in its order, read off its document
/// without building it.
fn site_ids(doc: &SiteDoc) -> SiteIds {
    let ids = doc.native["obstacles"]
        .as_array()
        .map(|os| {
            os.iter()
                .filter_map(|o| o["id"].as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    SiteIds::new(ids)
}

/// Where sessions live and how they are flushed.
#[derive(Debug, Clone)]
pub struct Disk {
    /// `DATA_DIR/sessions`.
    pub root: PathBuf,
    /// When appends reach the disk.
    pub policy: FsyncPolicy,
    /// A snapshot is written once the journal holds this many records.
    pub snapshot_every: u64,
}

/// One session's open files.
#[derive(Debug)]
pub struct SessionFiles {
    dir: PathBuf,
    created_at: String,
    journal: Journal,
    seq: u64,
    in_journal: u64,
    dirty: bool,
    /// The answer to the request that created the session, if it had a key.
    create_answer: Option<Remembered>,
}

/// A session read back from disk.
pub struct Loaded {
    /// Its id.
    pub id: String,
    /// RFC 3339 creation time.
    pub created_at: String,
    /// The state.
    pub session: Session,
    /// Answers to remember for its keys.
    pub remembered: Vec<Remembered>,
    /// Its open files.
    pub files: SessionFiles,
}

impl Disk {
    /// Prepares `data_dir`: creates it, and finishes deletions a crash cut short.
    pub fn open(data_dir: &Path, policy: FsyncPolicy, snapshot_every: u64) -> io::Result<Disk> {
        let root = data_dir.join("sessions");
        // Every fault names the path it is about: "Read-only file system"
        // alone does not say which directory to fix.
        let at = |path: &Path| {
            let path = path.display().to_string();
            move |e: io::Error| io::Error::new(e.kind(), format!("{path}: {e}"))
        };
        journal::create_private_dir_all(data_dir).map_err(at(data_dir))?;
        journal::create_private_dir_all(&root).map_err(at(&root))?;
        for entry in std::fs::read_dir(&root).map_err(at(&root))? {
            let path = entry.map_err(at(&root))?.path();
            if path.extension().is_some_and(|e| e == "deleted") {
                std::fs::remove_dir_all(&path).map_err(at(&path))?;
            }
        }
        // A directory that can be read but not written is found now, not at
        // the first session's creation.
        let probe = root.join(".writable");
        std::fs::write(&probe, b"").map_err(at(&root))?;
        std::fs::remove_file(&probe).map_err(at(&probe))?;
        Ok(Disk {
            root,
            policy,
            snapshot_every: snapshot_every.max(1),
        })
    }

    /// Creates session `id`'s directory with its first records.
    pub fn create(
        &self,
        id: &str,
        created_at: &str,
        changes: Vec<Change>,
        remember: Option<Remembered>,
    ) -> io::Result<SessionFiles> {
        let dir = self.root.join(id);
        journal::create_private_dir(&dir)?;
        let written = (|| {
            let mut files = SessionFiles {
                journal: Journal::open(&dir.join("journal.log"), 0)?,
                dir: dir.clone(),
                created_at: created_at.to_string(),
                seq: 0,
                in_journal: 0,
                dirty: false,
                create_answer: remember.clone(),
            };
            files.append(changes, remember, self.policy)?;
            if self.policy == FsyncPolicy::Always {
                // The journal's entry in the new directory, and the new
                // directory's entry, must reach the disk too.
                journal::sync_dir(&dir)?;
                journal::sync_dir(&self.root)?;
            }
            Ok(files)
        })();
        if written.is_err() {
            // Nothing half made is left to be read back at the next start.
            let _ = std::fs::remove_dir_all(&dir);
        }
        written
    }

    /// Deletes session `id` from disk: renamed aside first, one atomic step
    /// and the point of no return, so a crash midway never brings it back.
    /// What fails after the rename is logged, not returned: the session is
    /// gone either way, and the next start removes what is left.
    pub fn delete(&self, id: &str) -> io::Result<()> {
        let dir = self.root.join(id);
        let aside = self.root.join(format!("{id}.deleted"));
        std::fs::rename(&dir, &aside)?;
        let cleanup = journal::sync_dir(&self.root).and_then(|()| std::fs::remove_dir_all(&aside));
        if let Err(e) = cleanup {
            tracing::warn!(session = id, error = %e, "deleted session's files not removed yet");
        }
        Ok(())
    }

    /// The session directories, by id.
    pub fn sessions(&self) -> io::Result<Vec<(String, PathBuf)>> {
        let mut out = Vec::new();
        for entry in std::fs::read_dir(&self.root)? {
            let path = entry?.path();
            let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
                continue;
            };
            if path.is_dir() && !name.contains('.') {
                out.push((name.to_string(), path.clone()));
            }
        }
        out.sort();
        Ok(out)
    }
}

impl SessionFiles {
    /// Appends changes as numbered records, the last carrying `remember`.
    pub fn append(
        &mut self,
        changes: Vec<Change>,
        remember: Option<Remembered>,
        policy: FsyncPolicy,
    ) -> io::Result<()> {
        let n = changes.len();
        let mut remember = remember;
        let payloads = changes
            .into_iter()
            .enumerate()
            .map(|(k, change)| {
                let record = Record {
                    seq: self.seq + 1 + k as u64,
                    change,
                    remember: if k + 1 == n { remember.take() } else { None },
                };
                serde_json::to_vec(&record).map_err(io::Error::other)
            })
            .collect::<io::Result<Vec<_>>>()?;
        self.journal.append(&payloads, policy)?;
        self.seq += n as u64;
        self.in_journal += n as u64;
        self.dirty = policy != FsyncPolicy::Always;
        Ok(())
    }

    /// Flushes appends not yet flushed.
    pub fn sync(&mut self) -> io::Result<()> {
        if self.dirty {
            self.journal.sync()?;
            self.dirty = false;
        }
        Ok(())
    }

    /// Whether the journal holds enough records to fold into a snapshot.
    pub fn snapshot_due(&self, every: u64) -> bool {
        self.in_journal >= every
    }

    /// Writes `session` (with its answers) as the snapshot and empties the
    /// journal it folds in.
    pub fn snapshot(&mut self, session: &Session, remembered: Vec<Remembered>) -> io::Result<()> {
        let snapshot = Snapshot::of(
            self.seq,
            &self.created_at,
            session,
            remembered,
            self.create_answer.clone(),
        );
        let bytes = serde_json::to_vec(&snapshot).map_err(io::Error::other)?;
        journal::write_snapshot(&self.dir.join("snapshot"), &bytes)?;
        self.journal.reset()?;
        self.in_journal = 0;
        self.dirty = false;
        Ok(())
    }

    /// The number of the last record written.
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// The answer to the creating request, if it had a key.
    pub fn create_answer(&self) -> Option<&Remembered> {
        self.create_answer.as_ref()
    }

    /// From now on every append fails as on a full disk (`/dev/full`).
    #[cfg(test)]
    pub fn fail_appends(&mut self) {
        self.journal = Journal::open(Path::new("/dev/full"), 0).expect("/dev/full opens");
    }
}

/// Reads session `id` back from `dir` at `now_ms`: the snapshot, then the
/// journal after it. A torn last record is dropped with a warning; any other
/// damage is an error naming the file, and the files are left as they are.
pub fn load(id: &str, dir: &Path, now_ms: u64) -> Result<Loaded, String> {
    let snapshot_path = dir.join("snapshot");
    let snapshot: Option<Snapshot> = journal::read_snapshot(&snapshot_path)
        .map_err(|e| format!("{}: {e}", snapshot_path.display()))?
        .map(|b| serde_json::from_slice(&b))
        .transpose()
        .map_err(|e| format!("{}: {e}", snapshot_path.display()))?;
    let journal_path = dir.join("journal.log");
    let bytes = match std::fs::read(&journal_path) {
        Ok(b) => b,
        Err(e) if e.kind() == io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(format!("{}: {e}", journal_path.display())),
    };
    let scan = journal::scan(&bytes);
    if let Some(f) = scan.fault {
        if !f.torn {
            return Err(format!(
                "{}: the record at byte {} fails its checksum and good records follow it: \
                 the file is damaged, not torn",
                journal_path.display(),
                f.offset
            ));
        }
        // Kept aside before the journal is cut, should anyone want to look.
        let aside = dir.join(format!("journal.torn-{}", f.offset));
        let _ = journal::write_private(&aside, &bytes[f.offset..]);
        tracing::warn!(
            session = id,
            offset = f.offset,
            dropped_bytes = bytes.len() - f.offset,
            kept_in = %aside.display(),
            "dropped a torn last journal record (a write cut short)"
        );
    }
    let mut replay =
        Replay::from(snapshot).map_err(|e| format!("{}: {e}", snapshot_path.display()))?;
    for raw in &scan.records {
        let record: Record = serde_json::from_slice(raw)
            .map_err(|e| format!("{}: a record does not parse: {e}", journal_path.display()))?;
        replay
            .apply(record)
            .map_err(|e| format!("{}: {e}", journal_path.display()))?;
    }
    let in_journal = scan.records.len() as u64;
    let good_len = scan.good_len as u64;
    let restored = replay
        .finish(now_ms)
        .map_err(|e| format!("{}: {e}", dir.display()))?;
    Ok(Loaded {
        id: id.to_string(),
        created_at: restored.created_at.clone(),
        session: restored.session,
        remembered: restored.remembered,
        files: SessionFiles {
            journal: Journal::open(&journal_path, good_len)
                .map_err(|e| format!("{}: {e}", journal_path.display()))?,
            dir: dir.to_path_buf(),
            created_at: restored.created_at,
            seq: restored.seq,
            in_journal,
            dirty: false,
            create_answer: restored.create_answer,
        },
    })
}

/// A session being rebuilt: the history first, the site kept aside.
#[derive(Default)]
struct Replay {
    session: Option<Session>,
    created_at: String,
    site: Option<SiteDoc>,
    seq: u64,
    next_observation: u64,
    remembered: Vec<Remembered>,
    create_answer: Option<Remembered>,
}

impl Replay {
    fn from(snapshot: Option<Snapshot>) -> Result<Replay, String> {
        let Some(s) = snapshot else {
            return Ok(Replay::default());
        };
        let settings = s
            .settings
            .apply(Settings::default())
            .map_err(|e| e.to_string())?;
        let mut session = Session::new(s.name, settings);
        if let Some(doc) = &s.site {
            session.expect_site(site_ids(doc));
        }
        for o in s.observations {
            session.commit_stored(o)?;
        }
        // After the history: a key finds its observation there, or beside it.
        let remembered = s
            .remembered
            .into_iter()
            .filter_map(|r| idempotency::resolve(r, &mut session))
            .collect();
        Ok(Replay {
            session: Some(session),
            created_at: s.created_at,
            site: s.site,
            seq: s.seq,
            next_observation: s.next_observation,
            remembered,
            create_answer: s.create_answer,
        })
    }

    fn apply(&mut self, record: Record) -> Result<(), String> {
        if record.seq <= self.seq {
            // Already in the snapshot: its journal was not emptied in time.
            return Ok(());
        }
        self.seq = record.seq;
        let remember = record.remember;
        match record.change {
            Change::Created {
                name,
                settings,
                created_at,
                site,
            } => {
                let settings = settings
                    .apply(Settings::default())
                    .map_err(|e| format!("record {}: {e}", record.seq))?;
                let mut session = Session::new(name, settings);
                if let Some(doc) = &site {
                    session.expect_site(site_ids(doc));
                }
                self.session = Some(session);
                self.created_at = created_at;
                self.site = site.map(|s| *s);
                self.create_answer = remember;
                return Ok(());
            }
            Change::Site { site } => {
                self.session(record.seq)?.expect_site(site_ids(&site));
                self.site = Some(*site);
            }
            Change::Observed(o) => {
                let session = self.session(record.seq)?;
                session
                    .commit_stored(*o)
                    .map_err(|e| format!("record {}: {e}", record.seq))?;
            }
            Change::Retracted { id } => {
                let session = self.session(record.seq)?;
                session
                    .retract(id, 0)
                    .map_err(|e| format!("record {}: {e}", record.seq))?;
            }
            Change::Deleted | Change::Expired => {
                return Err(format!(
                    "record {}: the session was removed; nothing follows that",
                    record.seq
                ));
            }
        }
        // Right after its change: the observation it answered is in the
        // history now, and a retraction later keeps it for the key.
        if let Some(r) = remember {
            let resolved = idempotency::resolve(r, self.session(record.seq)?);
            self.remembered.extend(resolved);
        }
        Ok(())
    }

    /// The session rebuilt: its site built once, after the whole history.
    fn finish(self, now_ms: u64) -> Result<Restored, String> {
        let Some(mut session) = self.session else {
            return Err("no session was ever created in it".into());
        };
        if let Some(doc) = &self.site {
            let site = doc
                .build()
                .map_err(|e| format!("its site does not build: {e}"))?;
            session.set_site(site, now_ms);
        }
        session.restore_next_observation(self.next_observation);
        Ok(Restored {
            session,
            created_at: self.created_at,
            seq: self.seq,
            remembered: self.remembered,
            create_answer: self.create_answer,
        })
    }

    fn session(&mut self, seq: u64) -> Result<&mut Session, String> {
        self.session
            .as_mut()
            .ok_or_else(|| format!("record {seq} comes before the session was created"))
    }
}
