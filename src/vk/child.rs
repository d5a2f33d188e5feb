//! A computation in a child process whose memory, processor time and wall time are bounded: what
//! stops a runaway compile of a user's shader (glslang's memory grows without bound under a macro
//! that expands exponentially, and its tree walks recurse as deep as an expression is long). Only
//! a process can be stopped from outside, so the work runs in a fork of this one (no exec: the
//! library cannot assume its own binary), on a thread with a large stack, and hands its bytes back
//! through a pipe.

use std::time::{Duration, Instant};

/// What the child may use.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Address space the child may add to what it inherits (RLIMIT_AS over the current size).
    pub memory_bytes: u64,
    /// Processor seconds (RLIMIT_CPU) and, twice that, wall seconds before it is killed (a lock
    /// another thread held at the fork would otherwise block it for ever).
    pub seconds: u64,
    /// Stack of the thread that forks, which is the child's only thread.
    pub stack_bytes: usize,
}

/// Why the child gave no result.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Failure {
    /// It was stopped by a signal: its memory, stack or processor time ran out (or it crashed).
    Signal(i32),
    /// It ran past the wall-time limit and was killed.
    Timeout,
    /// It exited without handing back a result (a panic), or the pipe failed.
    NoResult(String),
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Signal(s) => write!(
                f,
                "stopped by signal {s} ({})",
                match *s {
                    libc::SIGXCPU => "its processor time ran out",
                    libc::SIGSEGV => "its stack ran out, or it crashed",
                    libc::SIGABRT | libc::SIGKILL => "its memory ran out",
                    _ => "it crashed",
                }
            ),
            Failure::Timeout => f.write_str("it did not finish in time and was stopped"),
            Failure::NoResult(why) => write!(f, "it gave no result ({why})"),
        }
    }
}

/// The process's current address-space size in bytes (`/proc/self/statm`), 0 where unknown.
fn address_space_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        // SAFETY: sysconf has no preconditions.
        .map_or(0, |pages| {
            pages * unsafe { libc::sysconf(libc::_SC_PAGESIZE) } as u64
        })
}

/// Runs `work` in a child process under `limits` and returns the bytes it produced.
pub fn isolated(limits: Limits, work: impl FnOnce() -> Vec<u8> + Send) -> Result<Vec<u8>, Failure> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(limits.stack_bytes)
            .spawn_scoped(s, move || fork_and_run(limits, work))
            .map_err(|e| Failure::NoResult(format!("cannot start its thread: {e}")))?
            .join()
            .map_err(|_| Failure::NoResult("its thread panicked".into()))?
    })
}

fn fork_and_run(limits: Limits, work: impl FnOnce() -> Vec<u8>) -> Result<Vec<u8>, Failure> {
    let mut fds = [0i32; 2];
    // SAFETY: fds has room for the two descriptors pipe writes.
    if unsafe { libc::pipe(fds.as_mut_ptr()) } != 0 {
        return Err(Failure::NoResult(format!(
            "pipe: {}",
            std::io::Error::last_os_error()
        )));
    }
    let (rd, wr) = (fds[0], fds[1]);
    let base = address_space_bytes();
    // SAFETY: the child runs only `work` on this thread (its only thread), writes to the pipe and
    // leaves with _exit, which runs no destructors or atexit handlers of the parent's state.
    // glibc's fork makes malloc usable in the child.
    let pid = unsafe { libc::fork() };
    if pid < 0 {
        // SAFETY: both descriptors are ours.
        unsafe {
            libc::close(rd);
            libc::close(wr);
        }
        return Err(Failure::NoResult(format!(
            "fork: {}",
            std::io::Error::last_os_error()
        )));
    }
    if pid == 0 {
        // SAFETY: in the child: descriptors it owns, limits on itself, stderr to /dev/null (an
        // allocation failure's message is the parent's to report), then _exit.
        unsafe {
            libc::close(rd);
            let null = libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY);
            if null >= 0 {
                libc::dup2(null, 2);
            }
            let mem = libc::rlimit {
                rlim_cur: base.saturating_add(limits.memory_bytes),
                rlim_max: base.saturating_add(limits.memory_bytes),
            };
            libc::setrlimit(libc::RLIMIT_AS, &mem);
            let cpu = libc::rlimit {
                rlim_cur: limits.seconds,
                rlim_max: limits.seconds + 1,
            };
            libc::setrlimit(libc::RLIMIT_CPU, &cpu);
        }
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
        let code = match out {
            Ok(bytes) => {
                let mut at = 0;
                while at < bytes.len() {
                    // SAFETY: the slice [at, len) is valid for reads; wr is the pipe's write end.
                    let n =
                        unsafe { libc::write(wr, bytes[at..].as_ptr().cast(), bytes.len() - at) };
                    if n <= 0 {
                        break;
                    }
                    at += n as usize;
                }
                i32::from(at < bytes.len())
            }
            Err(_) => 2,
        };
        // SAFETY: ends the child without unwinding into the parent's frames.
        unsafe { libc::_exit(code) }
    }
    // SAFETY: the parent keeps the read end only.
    unsafe { libc::close(wr) };
    let deadline = Instant::now() + Duration::from_secs(2 * limits.seconds.max(1));
    let mut out = Vec::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut timed_out = false;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            timed_out = true;
            break;
        }
        let mut p = libc::pollfd {
            fd: rd,
            events: libc::POLLIN,
            revents: 0,
        };
        // SAFETY: one valid pollfd.
        let r = unsafe { libc::poll(&mut p, 1, left.as_millis().min(i32::MAX as u128) as i32) };
        if r < 0 {
            if std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            break;
        }
        if r == 0 {
            continue;
        }
        // SAFETY: buf is valid for writes of its length; rd is the pipe's read end.
        let n = unsafe { libc::read(rd, buf.as_mut_ptr().cast(), buf.len()) };
        if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
            continue;
        }
        if n <= 0 {
            break; // end of file: the child closed its end (it has exited)
        }
        out.extend_from_slice(&buf[..n as usize]);
    }
    let mut status = 0;
    // SAFETY: pid is our child; rd is ours. A child past its deadline is killed first, so the
    // wait returns.
    unsafe {
        libc::close(rd);
        if timed_out {
            libc::kill(pid, libc::SIGKILL);
        }
        libc::waitpid(pid, &mut status, 0);
    }
    if timed_out {
        return Err(Failure::Timeout);
    }
    if libc::WIFSIGNALED(status) {
        return Err(Failure::Signal(libc::WTERMSIG(status)));
    }
    match libc::WEXITSTATUS(status) {
        0 => Ok(out),
        2 => Err(Failure::NoResult("it panicked".into())),
        c => Err(Failure::NoResult(format!("exit status {c}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: Limits = Limits {
        memory_bytes: 256 << 20,
        seconds: 20,
        stack_bytes: 8 << 20,
    };

    #[test]
    fn a_child_hands_back_its_bytes() {
        let big: Vec<u8> = (0..300_000u32).map(|k| k as u8).collect();
        let want = big.clone();
        assert_eq!(isolated(LIMITS, move || big).unwrap(), want);
    }

    #[test]
    fn a_child_past_its_memory_is_stopped_and_the_parent_goes_on() {
        let r = isolated(LIMITS, || {
            let mut v: Vec<Vec<u8>> = Vec::new();
            loop {
                v.push(vec![1u8; 16 << 20]);
                if v.len() > 1 << 20 {
                    return Vec::new();
                }
            }
        });
        assert!(matches!(r, Err(Failure::Signal(_))), "{r:?}");
    }

    #[test]
    fn a_panicking_child_gives_no_result() {
        let r = isolated(LIMITS, || panic!("no"));
        assert_eq!(r, Err(Failure::NoResult("it panicked".into())));
    }
}
