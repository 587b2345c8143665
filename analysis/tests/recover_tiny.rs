//! Regression test (found by the `ingest` fuzz target): `recover` on a file
//! cut inside the start magic (one byte, 0x89) subtracted the magic's length
//! from the file's and panicked with an overflow. It must refuse cleanly.

#[test]
fn recover_of_a_file_cut_inside_the_magic_is_refused_without_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("one.mcap");
    std::fs::write(&input, [0x89u8]).unwrap();
    let out = dir.path().join("out.mcap");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
        .arg("recover")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let code = o.status.code();
    assert!(
        matches!(code, Some(1) | Some(4)),
        "exit {code:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("panicked"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read(&input).unwrap(),
        vec![0x89u8],
        "the input is never modified"
    );
}
