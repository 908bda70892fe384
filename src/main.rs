/// mimalloc keeps freed memory for reuse where the system allocator hands large blocks back to
/// the kernel after each use, which made every large temporary cost page faults again (see
/// ARCHITECTURE.md).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    tessera::cli::main()
}
