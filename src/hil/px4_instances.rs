//! Who may start PX4 SITL as instance `i` on this machine: one lock file per instance,
//! `$TMPDIR/rflysat-px4/instance-I.lock`, held with an exclusive `flock` for as long as the
//! instance is in use (the kernel drops it when the holder's file closes, however the process
//! ends, so a crashed run leaves nothing to clean up).
//!
//! Every PX4 SITL instance rflysat starts goes through here: a run's rig pool holds the
//! instances of its PX4 rigs for the whole run ([`claim_for_run`]), `--twin` claims free ones
//! ([`claim_free`]), and the PX4 tests claim theirs the same way before they hand them to
//! the `rflysat run` they start. So parallel rflysat processes and parallel test binaries
//! never start two PX4s as one instance (two PX4s on one instance share PX4's simulator,
//! ground-station and onboard ports and its `/tmp/px4-sock-I` daemon socket).
//!
//! Handing over: a process may claim instances and start `rflysat run` on them; the child
//! sees in `/proc/locks` that its parent holds the lock and uses the instance (the parent
//! keeps holding it until the child is done).
//!
//! The instance numbers are PX4's port scheme ([`crate::campaign::px4_sitl`]).

use crate::campaign::px4_sitl::PX4_MAX_INSTANCES;
use std::fs::File;
use std::os::unix::fs::MetadataExt;
use std::os::unix::io::AsRawFd;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The directory of the lock files (`$TMPDIR/rflysat-px4`, `/tmp/rflysat-px4` by default).
pub fn lock_dir() -> PathBuf {
    std::env::temp_dir().join("rflysat-px4")
}

/// The lock file of instance `i`.
pub fn lock_path(i: u16) -> PathBuf {
    lock_dir().join(format!("instance-{i}.lock"))
}

/// A PX4 SITL instance this process may start PX4 as, until dropped.
#[derive(Debug)]
pub struct Px4Instance {
    number: u16,
    /// `None`: the parent process holds the lock for us.
    _lock: Option<File>,
}

impl Px4Instance {
    pub fn number(&self) -> u16 {
        self.number
    }
}

fn open_lock(i: u16) -> Result<File, String> {
    if i >= PX4_MAX_INSTANCES {
        return Err(format!(
            "PX4 SITL instance {i} is out of range (0 … {})",
            PX4_MAX_INSTANCES - 1
        ));
    }
    let dir = lock_dir();
    std::fs::create_dir_all(&dir).map_err(|e| {
        format!(
            "create the PX4 instance lock directory {}: {e}",
            dir.display()
        )
    })?;
    let path = lock_path(i);
    std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| format!("open {}: {e}", path.display()))
}

/// Claim instance `i` if no one holds it: `Ok(None)` when it is held (by another process,
/// or by another claim in this one).
pub fn try_claim(i: u16) -> Result<Option<Px4Instance>, String> {
    let f = open_lock(i)?;
    // SAFETY: flock(2) on a descriptor this File owns; no memory involved.
    let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    Ok((r == 0).then_some(Px4Instance {
        number: i,
        _lock: Some(f),
    }))
}

/// Claim `n` instances no one holds, from the highest number down (campaigns name low ones).
pub fn claim_free(n: usize) -> Result<Vec<Px4Instance>, String> {
    let mut out = Vec::new();
    for i in (0..PX4_MAX_INSTANCES).rev() {
        if out.len() == n {
            break;
        }
        if let Some(c) = try_claim(i)? {
            out.push(c);
        }
    }
    if out.len() < n {
        return Err(format!(
            "{n} PX4 SITL instance(s) are needed and only {} of {PX4_MAX_INSTANCES} are free \
             (other rflysat runs hold the rest; lock files in {})",
            out.len(),
            lock_dir().display()
        ));
    }
    Ok(out)
}

/// Claim instance `i` for a run: at once if free, as a hand-over if the parent process
/// holds it, else waiting up to `wait` for its holder to finish (`notice` is called once
/// when the wait begins).
pub fn claim_for_run(
    i: u16,
    wait: Duration,
    notice: &mut dyn FnMut(&str),
) -> Result<Px4Instance, String> {
    let deadline = Instant::now() + wait;
    let mut told = false;
    loop {
        if let Some(c) = try_claim(i)? {
            return Ok(c);
        }
        if held_by_parent(&lock_path(i)) {
            return Ok(Px4Instance {
                number: i,
                _lock: None,
            });
        }
        if Instant::now() >= deadline {
            return Err(format!(
                "PX4 SITL instance {i} is in use by another process (it holds {}) and was not \
                 freed within {:.0} s: wait for that run, or give the rig another instance \
                 (port 4560 + i)",
                lock_path(i).display(),
                wait.as_secs_f64()
            ));
        }
        if !told {
            told = true;
            notice(&format!(
                "PX4 SITL instance {i} is in use by another process ({}); waiting up to {:.0} s",
                lock_path(i).display(),
                wait.as_secs_f64()
            ));
        }
        // Polling a lock held by another process (flock has no timed wait).
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Whether this process's parent holds an flock on `path` (read from `/proc/locks`).
fn held_by_parent(path: &Path) -> bool {
    let Ok(meta) = std::fs::metadata(path) else {
        return false;
    };
    // SAFETY: getppid(2) has no preconditions.
    let parent = unsafe { libc::getppid() };
    let text = std::fs::read_to_string("/proc/locks").unwrap_or_default();
    flock_holders(&text, meta.dev(), meta.ino()).contains(&parent)
}

/// The pids holding an FLOCK on the file (`dev`, `ino`) according to `/proc/locks` text
/// (lines `N: FLOCK ADVISORY WRITE PID MAJ:MIN:INODE START END`; waiters, `N: -> …`, hold
/// nothing).
fn flock_holders(text: &str, dev: u64, ino: u64) -> Vec<i32> {
    let (major, minor) = (libc::major(dev), libc::minor(dev));
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.get(1) != Some(&"FLOCK") {
                return None;
            }
            let pid: i32 = f.get(4)?.parse().ok()?;
            let mut id = f.get(5)?.split(':');
            let maj = u32::from_str_radix(id.next()?, 16).ok()?;
            let min = u32::from_str_radix(id.next()?, 16).ok()?;
            let inode: u64 = id.next()?.parse().ok()?;
            (maj == major && min == minor && inode == ino).then_some(pid)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_claims_in_one_process_never_share_an_instance() {
        let a = claim_free(2).unwrap();
        let b = claim_free(2).unwrap();
        for x in &a {
            assert!(b.iter().all(|y| y.number() != x.number()), "{a:?} {b:?}");
            assert!(try_claim(x.number()).unwrap().is_none());
        }
        let n = a[0].number();
        drop(a);
        // Freed with its holder.
        assert!(try_claim(n).unwrap().is_some());
    }

    #[test]
    fn out_of_range_instances_are_refused() {
        let e = try_claim(PX4_MAX_INSTANCES).unwrap_err();
        assert!(e.contains("out of range"), "{e}");
    }

    #[test]
    fn proc_locks_lines_name_their_holders() {
        let dev = libc::makedev(0xfd, 0x01);
        let text = "1: FLOCK  ADVISORY  WRITE 4242 fd:01:77 0 EOF\n\
                    1: -> FLOCK  ADVISORY  WRITE 4343 fd:01:77 0 EOF\n\
                    2: POSIX  ADVISORY  WRITE 4444 fd:01:77 0 EOF\n\
                    3: FLOCK  ADVISORY  WRITE 4545 fd:01:78 0 EOF\n";
        assert_eq!(flock_holders(text, dev, 77), vec![4242]);
    }

    #[test]
    fn a_claim_held_by_this_process_shows_in_proc_locks() {
        let a = claim_free(1).unwrap();
        let meta = std::fs::metadata(lock_path(a[0].number())).unwrap();
        let text = std::fs::read_to_string("/proc/locks").unwrap();
        let me = std::process::id() as i32;
        assert!(
            flock_holders(&text, meta.dev(), meta.ino()).contains(&me),
            "{text}"
        );
    }
}
