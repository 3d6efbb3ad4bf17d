//! The committed C header is what cbindgen makes of the source now.
//! Regenerate it with `FFP_BLESS=1 cargo test -p ffp-capi --test header`.

#[test]
fn header_is_up_to_date() {
    let crate_dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{crate_dir}/cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut out);
    let path = format!("{crate_dir}/include/ffp_solver.h");
    if std::env::var_os("FFP_BLESS").is_some() {
        std::fs::write(&path, &out).unwrap();
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == out,
        "{path} is out of date: run FFP_BLESS=1 cargo test -p ffp-capi --test header"
    );
}
