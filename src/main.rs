//! The `decant` command line.

fn main() {
    one_arena_per_core();
    let code = match decant::cli::run(std::env::args_os()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}

/// At most one glibc malloc arena per core (its default is eight per core). The recorder's
/// threads (the SDK's batcher and file sink, the liquid drawer) each took an arena of their own,
/// and a block freed in one cannot serve another: a 1 000-cup recording peaked at 350 MB, 321 MB
/// with two arenas on this two-core machine, in the same time. Called before any thread starts.
fn one_arena_per_core() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        // SAFETY: `mallopt` only sets an allocator parameter; no other thread exists yet.
        unsafe {
            libc::mallopt(libc::M_ARENA_MAX, cores.clamp(1, 64) as libc::c_int);
        }
    }
}
