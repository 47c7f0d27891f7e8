//! The pictures the READMEs show are what the samples render: every entry of
//! `docs/gallery.tsv` is rendered again on lavapipe and compared with the committed PNG.
//! When a sample's output changes on purpose, run `scripts/render-images.sh` and commit
//! the images.
//!
//! lavapipe's own output depends on the CPU family: its sRGB store is built on the x86
//! `rsqrtps`, whose low bits differ between families (`reference::cpu`). So the
//! comparison is exact on the family that rendered the images (its `rsqrtps` signature
//! is in `docs/gallery-cpu.txt`), and on another family allows exactly what that
//! difference explains: one step per sRGB store on the pixel's path (the `srgb_stores`
//! column of `docs/gallery.tsv`), in the colour channels only, with alpha and size equal.

#![forbid(unsafe_code)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use reference::cpu::RsqrtSignature;

/// One line of `docs/gallery.tsv`.
struct Entry {
    path: String,
    sample: String,
    /// sRGB stores in sequence on the longest path to a pixel: how many steps a
    /// different `rsqrtps` can move it.
    srgb_stores: u8,
    args: Vec<String>,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn entries() -> Vec<Entry> {
    let list = std::fs::read_to_string(root().join("docs/gallery.tsv")).unwrap();
    list.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|(n, line)| {
            let cols: Vec<&str> = line.split('\t').collect();
            assert!(
                (3..=4).contains(&cols.len()),
                "docs/gallery.tsv line {}: expected path, sample, srgb_stores[, arguments]",
                n + 1
            );
            Entry {
                path: cols[0].to_owned(),
                sample: cols[1].to_owned(),
                srgb_stores: cols[2].parse().unwrap_or_else(|_| {
                    panic!("docs/gallery.tsv line {}: srgb_stores {:?}", n + 1, cols[2])
                }),
                args: cols.get(3).map_or(vec![], |a| {
                    a.split(' ')
                        .filter(|s| !s.is_empty())
                        .map(String::from)
                        .collect()
                }),
            }
        })
        .collect()
}

/// Renders `e` with its sample binary (run through `wrapper`, e.g. an emulator, if given).
fn render(e: &Entry, out: &Path, wrapper: &[&str]) {
    // Every sample binary sits beside this one in the target directory.
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_triangle")).with_file_name(&e.sample);
    let mut cmd = match wrapper.split_first() {
        Some((w, rest)) => {
            let mut c = Command::new(w);
            c.args(rest).arg(&exe);
            c
        }
        None => Command::new(&exe),
    };
    let status = cmd
        .args(["--device", "llvmpipe", "--out", out.to_str().unwrap()])
        .args(&e.args)
        .current_dir(root())
        .env("XDG_RUNTIME_DIR", "/tmp")
        .output()
        .unwrap_or_else(|err| panic!("{}: {err}", exe.display()));
    assert!(
        status.status.success(),
        "{} {:?}: {}",
        e.sample,
        e.args,
        String::from_utf8_lossy(&status.stderr)
    );
}

/// How two renders of one picture differ.
#[derive(Debug, PartialEq, Eq)]
struct Difference {
    same_size: bool,
    /// Pixels with any channel different.
    pixels: usize,
    /// Largest colour (rgb) difference.
    max_rgb: u8,
    /// Pixels whose alpha differs.
    alpha: usize,
}

impl Difference {
    fn of(a: &image::RgbaImage, b: &image::RgbaImage) -> Self {
        if a.dimensions() != b.dimensions() {
            return Self {
                same_size: false,
                pixels: 0,
                max_rgb: 0,
                alpha: 0,
            };
        }
        let mut d = Self {
            same_size: true,
            pixels: 0,
            max_rgb: 0,
            alpha: 0,
        };
        for (p, q) in a.pixels().zip(b.pixels()) {
            d.pixels += (p != q) as usize;
            d.alpha += (p[3] != q[3]) as usize;
            for c in 0..3 {
                d.max_rgb = d.max_rgb.max(p[c].abs_diff(q[c]));
            }
        }
        d
    }

    /// Identical.
    fn exact(&self) -> bool {
        self.same_size && self.pixels == 0
    }

    /// Explained by another `rsqrtps`: at most `steps` in colour, nothing in alpha.
    fn within(&self, steps: u8) -> bool {
        self.same_size && self.alpha == 0 && self.max_rgb <= steps
    }
}

/// The `rsqrtps` signature of the CPU family the gallery was rendered on.
fn gallery_signature() -> RsqrtSignature {
    let text = std::fs::read_to_string(root().join("docs/gallery-cpu.txt")).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("rsqrtps\t"))
        .and_then(RsqrtSignature::parse)
        .expect("docs/gallery-cpu.txt: no `rsqrtps<TAB>rsqrtps(1.0)=0x... fnv64=...` line")
}

#[test]
fn committed_images_match_what_the_samples_render() {
    let dir = common::out_dir("gallery");
    let gallery = gallery_signature();
    let host = RsqrtSignature::host();
    let exact = host == Some(gallery);
    println!(
        "gallery: rendered on {gallery}; this host: {}; comparison: {}",
        host.map_or("no rsqrtps".into(), |h| h.to_string()),
        if exact {
            "exact (same rsqrtps family)"
        } else {
            "within one step per sRGB store, alpha exact (another rsqrtps family)"
        }
    );
    let mut checked = 0;
    let mut stale = Vec::new();
    for e in entries() {
        let out = dir.join(e.path.replace('/', "_"));
        render(&e, &out, &[]);
        let committed = image::open(root().join(&e.path))
            .unwrap_or_else(|err| panic!("{}: {err}", e.path))
            .to_rgba8();
        let fresh = image::open(&out).unwrap().to_rgba8();
        let d = Difference::of(&committed, &fresh);
        let ok = if exact {
            d.exact()
        } else {
            d.within(e.srgb_stores)
        };
        if !d.exact() {
            println!(
                "  {}: {d:?} (allowed {} steps)",
                e.path,
                if exact { 0 } else { e.srgb_stores }
            );
        }
        if !ok {
            stale.push(e.path.clone());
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

/// The allowance on another CPU family, shown on one: lavapipe under QEMU's x86
/// emulator (`qemu-x86_64 -cpu max,-avx2`), whose `rsqrtps` is an exact `1/sqrt`
/// (`tests/fixtures/cpu/qemu-tcg-7.2`; without AVX2 because QEMU 7.2 emulates
/// llvmpipe's AVX2 8-bit filtering wrongly, see its README). Its renders differ from the
/// committed ones (so the exact comparison would fail) by no more than the entries'
/// sRGB-store bounds: a blitted sRGB mip chain (2 stores), and a rendered texture with
/// a normal map and a mip chain (3).
#[test]
fn another_cpu_family_differs_by_what_its_rsqrtps_explains() {
    let Some(qemu) = ["/usr/bin/qemu-x86_64", "/usr/local/bin/qemu-x86_64"]
        .into_iter()
        .find(|p| Path::new(p).is_file())
    else {
        common::skip(
            "gallery on an emulated CPU family",
            "qemu-x86_64 not found (package qemu-user; scripts/setup.sh installs it)",
        );
        return;
    };
    let dir = common::out_dir("gallery-qemu");
    let wanted = [
        "samples/gltf_viewer/gltf_viewer.png",
        "samples/render_to_texture/render_to_texture.png",
    ];
    let mut seen = 0;
    for e in entries()
        .into_iter()
        .filter(|e| wanted.contains(&e.path.as_str()))
    {
        let out = dir.join(e.path.replace('/', "_"));
        render(&e, &out, &[qemu, "-cpu", "max,-avx2"]);
        let committed = image::open(root().join(&e.path)).unwrap().to_rgba8();
        let fresh = image::open(&out).unwrap().to_rgba8();
        let d = Difference::of(&committed, &fresh);
        println!(
            "qemu-x86_64 -cpu max,-avx2, {}: {d:?}, allowed {}",
            e.path, e.srgb_stores
        );
        assert!(!d.exact(), "{}: identical on an emulated rsqrtps", e.path);
        assert!(d.within(e.srgb_stores), "{}: {d:?}", e.path);
        seen += 1;
    }
    assert_eq!(seen, wanted.len());
}

#[test]
fn a_difference_beyond_the_rsqrtps_allowance_is_stale() {
    let a = image::RgbaImage::from_pixel(8, 4, image::Rgba([100, 2, 3, 255]));
    let mut b = a.clone();
    assert!(Difference::of(&a, &b).exact());
    // One step in one colour channel: not exact, within one store's allowance.
    b.put_pixel(7, 3, image::Rgba([101, 2, 3, 255]));
    let d = Difference::of(&a, &b);
    assert_eq!((d.exact(), d.within(0), d.within(1)), (false, false, true));
    // Two steps: within two stores only.
    b.put_pixel(0, 0, image::Rgba([98, 2, 3, 255]));
    let d = Difference::of(&a, &b);
    assert_eq!(
        (d.pixels, d.max_rgb, d.within(1), d.within(2)),
        (2, 2, false, true)
    );
    // Alpha is stored linearly, the same on every CPU: one step there is never explained.
    let mut c = a.clone();
    c.put_pixel(3, 1, image::Rgba([100, 2, 3, 254]));
    let d = Difference::of(&a, &c);
    assert_eq!((d.alpha, d.within(3)), (1, false));
    // Nor is another size.
    let d = Difference::of(
        &a,
        &image::RgbaImage::from_pixel(4, 8, image::Rgba([100, 2, 3, 255])),
    );
    assert!(!d.within(255));
}
