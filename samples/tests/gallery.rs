//! The pictures the READMEs show are what the samples render: every entry of
//! `docs/gallery.tsv` is rendered again on lavapipe and compared with the committed PNG,
//! pixel for pixel. When a sample's output changes on purpose, run
//! `scripts/render-images.sh` and commit the images.

mod common;

use std::path::PathBuf;

#[test]
fn committed_images_match_what_the_samples_render() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let list = std::fs::read_to_string(root.join("docs/gallery.tsv")).unwrap();
    let dir = common::out_dir("gallery");
    let mut checked = 0;
    let mut stale = Vec::new();
    for line in list
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
    {
        let cols: Vec<&str> = line.split('\t').collect();
        let (path, sample) = (cols[0], cols[1]);
        let args: Vec<&str> = cols
            .get(2)
            .map_or(vec![], |a| a.split(' ').filter(|s| !s.is_empty()).collect());
        // Every sample binary sits beside this one in the target directory.
        let exe = PathBuf::from(env!("CARGO_BIN_EXE_triangle")).with_file_name(sample);
        let out = dir.join(path.replace('/', "_"));
        let mut all = vec!["--device", "llvmpipe", "--out", out.to_str().unwrap()];
        all.extend(&args);
        let status = std::process::Command::new(&exe)
            .args(&all)
            .current_dir(&root)
            .env("XDG_RUNTIME_DIR", "/tmp")
            .output()
            .unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
        assert!(
            status.status.success(),
            "{sample} {args:?}: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        let committed = image::open(root.join(path))
            .unwrap_or_else(|e| panic!("{path}: {e}"))
            .to_rgba8();
        let fresh = image::open(&out).unwrap().to_rgba8();
        if committed.dimensions() != fresh.dimensions() || committed.as_raw() != fresh.as_raw() {
            stale.push(path.to_owned());
        }
        checked += 1;
    }
    println!("gallery: {checked} images checked, {} stale", stale.len());
    assert!(checked >= 9, "only {checked} gallery entries");
    assert!(
        stale.is_empty(),
        "stale README images (run scripts/render-images.sh): {stale:?}"
    );
}

/// Same size and the same bytes.
fn same_image(a: &image::RgbaImage, b: &image::RgbaImage) -> bool {
    a.dimensions() == b.dimensions() && a.as_raw() == b.as_raw()
}

#[test]
fn one_changed_pixel_or_another_size_is_stale() {
    let a = image::RgbaImage::from_pixel(8, 4, image::Rgba([1, 2, 3, 255]));
    let mut b = a.clone();
    assert!(same_image(&a, &b));
    b.put_pixel(7, 3, image::Rgba([1, 2, 4, 255]));
    assert!(!same_image(&a, &b));
    assert!(!same_image(
        &a,
        &image::RgbaImage::from_pixel(4, 8, image::Rgba([1, 2, 3, 255]))
    ));
}
