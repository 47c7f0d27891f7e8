//! Test support for windows: what an X server shows, read back from outside the process
//! that drew it. A private virtual X server ([`VirtualDisplay`], `Xvfb`), a window
//! manager on it (`jwm`, so that minimising a window is real), window captures with
//! `xwd` parsed here ([`parse_xwd`]), and the window manager's view of a window (`xprop`,
//! `xdotool`).
//!
//! Xvfb has no compositor: a window's pixels on the screen are what was last presented
//! to it, so a capture of a visible window is the presented frame.
//!
//! The tools come from Debian packages that `scripts/setup.sh` installs; [`missing_tools`]
//! names the ones absent so that tests can record a skip instead of failing.

use anyhow::{anyhow, bail, Context as _, Result};
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The external tools this module runs, each with the Debian package that has it.
pub const TOOLS: [(&str, &str); 5] = [
    ("Xvfb", "xvfb"),
    ("xwd", "x11-apps"),
    ("xprop", "x11-utils"),
    ("xdotool", "xdotool"),
    ("jwm", "jwm"),
];

/// The tools of `wanted` (names from [`TOOLS`]) that are not on `PATH`, as
/// `"tool (Debian package p)"`.
pub fn missing_tools(wanted: &[&str]) -> Vec<String> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    wanted
        .iter()
        .filter(|tool| !std::env::split_paths(&path).any(|dir| dir.join(tool).is_file()))
        .map(|tool| {
            let package = TOOLS
                .iter()
                .find(|(t, _)| t == tool)
                .map_or("?", |(_, p)| p);
            format!("{tool} (Debian package {package})")
        })
        .collect()
}

/// What an X server showed in a rectangle: 8-bit RGB, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Capture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` RGB triples.
    pub rgb: Vec<u8>,
}

impl Capture {
    /// The pixel at (`x`, `y`), from the top left.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Compares with `rgba` (an RGBA8 image of the same size, alpha ignored: the
    /// window's visual has none): how many pixels differ, and the largest difference of
    /// one channel. An error if the sizes differ.
    pub fn diff_rgba(&self, width: u32, height: u32, rgba: &[u8]) -> Result<Diff> {
        if (width, height) != (self.width, self.height) {
            bail!(
                "the capture is {}x{}, the image {width}x{height}",
                self.width,
                self.height
            );
        }
        if rgba.len() != width as usize * height as usize * 4 {
            bail!("{} bytes for a {width}x{height} RGBA image", rgba.len());
        }
        let mut diff = Diff::default();
        for (i, (c, r)) in self
            .rgb
            .chunks_exact(3)
            .zip(rgba.chunks_exact(4))
            .enumerate()
        {
            let d = (0..3).map(|k| c[k].abs_diff(r[k])).max().unwrap_or(0);
            if d > 0 {
                diff.differing += 1;
                if diff.first.is_none() {
                    let (x, y) = (i as u32 % width, i as u32 / width);
                    diff.first = Some((x, y, [c[0], c[1], c[2]], [r[0], r[1], r[2]]));
                }
            }
            diff.max = diff.max.max(d);
        }
        Ok(diff)
    }
}

/// How a capture differs from an image ([`Capture::diff_rgba`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Diff {
    /// Pixels with any channel different.
    pub differing: usize,
    /// Largest difference of one channel.
    pub max: u8,
    /// The first differing pixel: x, y, captured RGB, image RGB.
    pub first: Option<(u32, u32, [u8; 3], [u8; 3])>,
}

fn be32(bytes: &[u8], at: usize) -> Result<u32> {
    bytes
        .get(at..at + 4)
        .map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
        .ok_or_else(|| {
            anyhow!(
                "XWD: the file ends at byte {}, inside the header",
                bytes.len()
            )
        })
}

/// Parses an X Window Dump (`xwd` output, file version 7): the header of 25 big-endian
/// 32-bit fields (its size first), the window name, the colour map, then the pixels as
/// the server laid them out (`ZPixmap`; 16, 24 or 32 bits per pixel in the header's byte
/// order, channels by the header's masks). Only true-colour and direct-colour visuals
/// are read (a colour-mapped screen is an error naming its class).
pub fn parse_xwd(bytes: &[u8]) -> Result<Capture> {
    let field = |i: usize| be32(bytes, i * 4);
    let header_size = field(0)? as usize;
    let version = field(1)?;
    if version != 7 {
        bail!("XWD: file version {version}, expected 7");
    }
    if header_size < 100 {
        bail!("XWD: header size {header_size}, expected at least 100");
    }
    let (format, width, height) = (field(2)?, field(4)?, field(5)?);
    let (byte_order, bits_per_pixel, bytes_per_line) = (field(7)?, field(11)?, field(12)?);
    let visual_class = field(13)?;
    let masks = [field(14)?, field(15)?, field(16)?];
    let ncolors = field(19)? as usize;
    if format != 2 {
        bail!("XWD: pixmap format {format}, expected 2 (ZPixmap)");
    }
    if !matches!(visual_class, 4 | 5) {
        bail!("XWD: visual class {visual_class}, expected TrueColor (4) or DirectColor (5)");
    }
    if !matches!(bits_per_pixel, 16 | 24 | 32) {
        bail!("XWD: {bits_per_pixel} bits per pixel, expected 16, 24 or 32");
    }
    if masks.contains(&0) {
        bail!("XWD: a colour mask is zero ({masks:x?})");
    }
    let bpp = bits_per_pixel as usize / 8;
    let (w, h, stride) = (width as usize, height as usize, bytes_per_line as usize);
    if stride < w * bpp {
        bail!("XWD: {stride} bytes per line for {w} pixels of {bpp} bytes");
    }
    // The colour map (12 bytes an entry) lies between the header and the pixels.
    let start = header_size + ncolors * 12;
    let end = start + stride * h;
    let pixels = bytes.get(start..end).ok_or_else(|| {
        anyhow!(
            "XWD: {w}x{h} pixels need bytes {start}..{end}, the file has {}",
            bytes.len()
        )
    })?;
    let channel = |p: u32, mask: u32| {
        let v = (p & mask) >> mask.trailing_zeros();
        let max = mask >> mask.trailing_zeros();
        ((v as u64 * 255 + max as u64 / 2) / max as u64) as u8
    };
    let mut rgb = Vec::with_capacity(w * h * 3);
    for row in pixels.chunks_exact(stride) {
        for px in row[..w * bpp].chunks_exact(bpp) {
            let p = px.iter().enumerate().fold(0u32, |acc, (i, &b)| {
                // LSBFirst (0): the first byte is the lowest.
                let shift = if byte_order == 0 { i } else { bpp - 1 - i };
                acc | (b as u32) << (8 * shift)
            });
            rgb.extend(masks.iter().map(|&m| channel(p, m)));
        }
    }
    Ok(Capture { width, height, rgb })
}

/// A private virtual X server (`Xvfb` on the first free display number), stopped on
/// drop, with an optional window manager. Nothing else draws on it, so windows of a test
/// are not covered by another test's.
pub struct VirtualDisplay {
    name: String,
    server: Child,
    window_manager: Option<Child>,
    scratch: PathBuf,
}

impl VirtualDisplay {
    /// Starts `Xvfb` with one `width` x `height` screen of depth 24 and waits until it
    /// accepts clients (`-displayfd`: it writes its display number once ready).
    pub fn start(width: u32, height: u32) -> Result<Self> {
        let mut server = Command::new("Xvfb")
            .args(["-displayfd", "1", "-nolisten", "tcp", "-screen", "0"])
            .arg(format!("{width}x{height}x24"))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .context("starting Xvfb (Debian package xvfb)")?;
        let mut line = String::new();
        let stdout = server.stdout.take().context("Xvfb's standard output")?;
        BufReader::new(stdout).read_line(&mut line)?;
        let number: u32 = match line.trim().parse() {
            Ok(n) => n,
            Err(_) => {
                let _ = server.kill();
                let status = server.wait()?;
                bail!("Xvfb did not report a display number ({status}; output {line:?})");
            }
        };
        let name = format!(":{number}");
        let scratch =
            std::env::temp_dir().join(format!("vkengine-x11-{}-{number}", std::process::id()));
        std::fs::create_dir_all(&scratch)?;
        Ok(Self {
            name,
            server,
            window_manager: None,
            scratch,
        })
    }

    /// The display's name, for `DISPLAY`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A command for `program` on this display.
    pub fn command(&self, program: &str) -> Command {
        command_on(&self.name, program)
    }

    /// Starts `jwm` (an EWMH window manager: it iconifies on request, and marks
    /// iconified windows `_NET_WM_STATE_HIDDEN`, which winit reads) with an empty
    /// configuration (no tray, menus or key bindings), and waits until it manages the
    /// screen (`_NET_SUPPORTING_WM_CHECK` on the root window).
    pub fn start_window_manager(&mut self) -> Result<()> {
        // Rarely (about 1 start in 20 here) jwm never takes the screen; it is started
        // again, up to three times, and what each try printed goes into the error.
        let mut tries = Vec::new();
        for attempt in 1..=3 {
            match self.try_window_manager(attempt) {
                Ok(()) => {
                    if !tries.is_empty() {
                        eprintln!(
                            "note: jwm took the screen on try {attempt}: {}",
                            tries.join("; ")
                        );
                    }
                    return Ok(());
                }
                Err(e) => tries.push(format!("try {attempt}: {e:#}")),
            }
        }
        bail!("jwm did not take the screen: {}", tries.join("; "))
    }

    /// One start of jwm, waiting up to 5 s for it to manage the screen.
    fn try_window_manager(&mut self, attempt: u32) -> Result<()> {
        if let Some(mut old) = self.window_manager.take() {
            let _ = old.kill();
            let _ = old.wait();
        }
        let config = self.scratch.join("jwmrc");
        std::fs::write(&config, "<?xml version=\"1.0\"?>\n<JWM></JWM>\n")?;
        let log_path = self.scratch.join(format!("jwm-{attempt}.log"));
        let log = std::fs::File::create(&log_path)?;
        let wm = self
            .command("jwm")
            .arg("-f")
            .arg(&config)
            .stdin(Stdio::null())
            .stdout(log.try_clone()?)
            .stderr(log)
            .spawn()
            .context("starting jwm (Debian package jwm)")?;
        self.window_manager = Some(wm);
        let start = Instant::now();
        loop {
            // Until jwm has set it, xprop may fail (the atom does not exist yet): keep
            // asking until the deadline.
            let root = self
                .xprop(&["-root", "_NET_SUPPORTING_WM_CHECK"])
                .unwrap_or_else(|e| format!("{e:#}"));
            if root.contains("window id #") {
                return Ok(());
            }
            if start.elapsed() > Duration::from_secs(5) {
                let exited = self
                    .window_manager
                    .as_mut()
                    .and_then(|w| w.try_wait().ok().flatten());
                bail!(
                    "not within 5 s ({}); jwm {}; its output: {:?}",
                    root.trim(),
                    exited.map_or("still running".to_owned(), |s| format!("exited ({s})")),
                    std::fs::read_to_string(&log_path).unwrap_or_default()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn run(&self, program: &str, args: &[&str]) -> Result<Vec<u8>> {
        run_on(&self.name, program, args)
    }

    fn xprop(&self, args: &[&str]) -> Result<String> {
        Ok(String::from_utf8_lossy(&self.run("xprop", args)?).into_owned())
    }

    /// What window `id` shows now ([`capture`]).
    pub fn capture(&self, id: u64) -> Result<Capture> {
        capture(&self.name, id)
    }

    /// What the whole screen shows now (`xwd -root`).
    pub fn capture_root(&self) -> Result<Capture> {
        parse_xwd(&self.run("xwd", &["-silent", "-root"])?).context("the capture of the screen")
    }

    /// Where window `id`'s inside is on the screen (x, y), by `xdotool
    /// getwindowgeometry` (which answers for an unmapped window too).
    pub fn window_position(&self, id: u64) -> Result<(u32, u32)> {
        let out = self.run(
            "xdotool",
            &["getwindowgeometry", "--shell", &id.to_string()],
        )?;
        let text = String::from_utf8_lossy(&out);
        let get = |key: &str| -> Result<u32> {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .and_then(|v| v.trim().parse().ok())
                .ok_or_else(|| anyhow!("no {key} in xdotool's answer: {text}"))
        };
        Ok((get("X=")?, get("Y=")?))
    }

    /// The window manager's state of window `id` (ICCCM `WM_STATE`): `Normal`, `Iconic`
    /// or `Withdrawn`; `None` while no window manager has set it.
    pub fn wm_state(&self, id: u64) -> Result<Option<String>> {
        let text = self.xprop(&["-id", &format!("{id:#x}"), "WM_STATE"])?;
        Ok(text
            .lines()
            .find_map(|l| l.trim().strip_prefix("window state: "))
            .map(str::to_owned))
    }

    /// Waits until [`VirtualDisplay::wm_state`] of `id` is `state`.
    pub fn wait_wm_state(&self, id: u64, state: &str) -> Result<()> {
        let start = Instant::now();
        loop {
            let now = self.wm_state(id)?;
            if now.as_deref() == Some(state) {
                return Ok(());
            }
            if start.elapsed() > Duration::from_secs(10) {
                bail!("window {id:#x} is {now:?}, not {state}, after 10 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Asks the window manager to iconify window `id` (`xdotool windowminimize`: the
    /// ICCCM `WM_CHANGE_STATE` message a taskbar or title-bar button sends).
    pub fn minimise(&self, id: u64) -> Result<()> {
        self.run("xdotool", &["windowminimize", &id.to_string()])?;
        Ok(())
    }

    /// Presses and releases `key` (an X keysym name: `F12`, `p`) in window `id`, as
    /// real input: `xdotool windowfocus --sync` then `xdotool key`, which goes through
    /// the XTEST extension (a synthetic `XSendEvent` would be flagged as sent).
    pub fn key(&self, id: u64, key: &str) -> Result<()> {
        self.run("xdotool", &["windowfocus", "--sync", &id.to_string()])?;
        self.run("xdotool", &["key", key])?;
        Ok(())
    }

    /// Asks the window manager to restore and raise window `id` (`xdotool
    /// windowactivate`: EWMH `_NET_ACTIVE_WINDOW`, what a taskbar click sends).
    pub fn activate(&self, id: u64) -> Result<()> {
        self.run("xdotool", &["windowactivate", &id.to_string()])?;
        Ok(())
    }
}

/// A command for `program` on X display `display`.
pub fn command_on(display: &str, program: &str) -> Command {
    let mut cmd = Command::new(program);
    cmd.env("DISPLAY", display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", "/tmp");
    cmd
}

/// Runs `program` with `args` on `display`; its standard output, or an error with its
/// standard error.
fn run_on(display: &str, program: &str, args: &[&str]) -> Result<Vec<u8>> {
    let out = command_on(display, program)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .with_context(|| format!("running {program}"))?;
    if !out.status.success() {
        bail!(
            "{program} {}: {}: {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(out.stdout)
}

/// What window `id` on `display` shows now: its inside, without a window manager's
/// frame (`xwd -id`; the window must be mapped and wholly on the screen).
pub fn capture(display: &str, id: u64) -> Result<Capture> {
    let id = format!("{id:#x}");
    parse_xwd(&run_on(display, "xwd", &["-silent", "-id", &id])?)
        .with_context(|| format!("the capture of window {id}"))
}

impl Capture {
    /// The `width` x `height` rectangle at (`x`, `y`), or an error if it leaves the
    /// capture.
    pub fn crop(&self, x: u32, y: u32, width: u32, height: u32) -> Result<Capture> {
        if x + width > self.width || y + height > self.height {
            bail!(
                "{width}x{height} at ({x}, {y}) leaves the {}x{} capture",
                self.width,
                self.height
            );
        }
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        for row in y..y + height {
            let start = (row as usize * self.width as usize + x as usize) * 3;
            rgb.extend_from_slice(&self.rgb[start..start + width as usize * 3]);
        }
        Ok(Capture { width, height, rgb })
    }
}

impl Drop for VirtualDisplay {
    fn drop(&mut self) {
        // Our own children, ended by their handles.
        for child in self.window_manager.iter_mut().chain([&mut self.server]) {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.scratch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An XWD file: `header` fields 2.. (after size and version), `ncolors` colour map
    /// entries, then `pixels`.
    fn xwd(fields: [u32; 23], ncolors: usize, pixels: &[u8]) -> Vec<u8> {
        let name = b"w\0";
        let mut out = Vec::new();
        out.extend(((100 + name.len()) as u32).to_be_bytes());
        out.extend(7u32.to_be_bytes());
        for f in fields {
            out.extend(f.to_be_bytes());
        }
        out.extend(name);
        out.extend(vec![0u8; ncolors * 12]);
        out.extend(pixels);
        out
    }

    /// 2x1, 32 bits per pixel, masks 0xff0000 / 0xff00 / 0xff, `order` 0 (LSB) or 1.
    fn header_2x1(order: u32, bpp: u32, stride: u32, class: u32) -> [u32; 23] {
        let mut f = [0u32; 23];
        f[0] = 2; // ZPixmap
        f[1] = 24;
        f[2] = 2; // width
        f[3] = 1; // height
        f[5] = order;
        f[9] = bpp;
        f[10] = stride;
        f[11] = class;
        f[12] = 0xff0000;
        f[13] = 0xff00;
        f[14] = 0xff;
        f[17] = 1; // ncolors
        f
    }

    #[test]
    fn reads_both_byte_orders_and_row_padding() {
        // 0x00102030 and 0x00a0b0c0, then two padding bytes.
        let lsb = [0x30, 0x20, 0x10, 0, 0xc0, 0xb0, 0xa0, 0, 9, 9];
        let c = parse_xwd(&xwd(header_2x1(0, 32, 10, 4), 1, &lsb)).unwrap();
        assert_eq!((c.width, c.height), (2, 1));
        assert_eq!(c.rgb, [0x10, 0x20, 0x30, 0xa0, 0xb0, 0xc0]);
        let msb = [0, 0x10, 0x20, 0x30, 0, 0xa0, 0xb0, 0xc0, 9, 9];
        let c = parse_xwd(&xwd(header_2x1(1, 32, 10, 4), 1, &msb)).unwrap();
        assert_eq!(c.rgb, [0x10, 0x20, 0x30, 0xa0, 0xb0, 0xc0]);
        let packed = [0x30, 0x20, 0x10, 0xc0, 0xb0, 0xa0];
        let c = parse_xwd(&xwd(header_2x1(0, 24, 6, 4), 1, &packed)).unwrap();
        assert_eq!(c.pixel(1, 0), [0xa0, 0xb0, 0xc0]);
    }

    #[test]
    fn scales_narrow_masks_to_eight_bits() {
        // RGB565: white and pure green.
        let mut f = header_2x1(0, 16, 4, 4);
        f[12] = 0xf800;
        f[13] = 0x07e0;
        f[14] = 0x001f;
        f[17] = 0; // no colour map
        let c = parse_xwd(&xwd(f, 0, &[0xff, 0xff, 0xe0, 0x07])).unwrap();
        assert_eq!(c.rgb, [255, 255, 255, 0, 255, 0]);
    }

    #[test]
    fn bad_files_are_errors_naming_the_field() {
        let good = xwd(header_2x1(0, 32, 8, 4), 1, &[0; 8]);
        let short = parse_xwd(&good[..good.len() - 1]).unwrap_err().to_string();
        assert!(short.contains("2x1 pixels need bytes"), "{short}");
        let header = parse_xwd(&good[..50]).unwrap_err().to_string();
        assert!(header.contains("inside the header"), "{header}");
        let pseudo = parse_xwd(&xwd(header_2x1(0, 32, 8, 3), 1, &[0; 8]))
            .unwrap_err()
            .to_string();
        assert!(pseudo.contains("visual class 3"), "{pseudo}");
        let mut bad_version = good.clone();
        bad_version[7] = 6;
        let v = parse_xwd(&bad_version).unwrap_err().to_string();
        assert!(v.contains("file version 6"), "{v}");
    }

    #[test]
    fn diff_counts_pixels_and_ignores_alpha() {
        let c = Capture {
            width: 2,
            height: 1,
            rgb: vec![1, 2, 3, 4, 5, 6],
        };
        let same = c.diff_rgba(2, 1, &[1, 2, 3, 0, 4, 5, 6, 99]).unwrap();
        assert_eq!((same.differing, same.max), (0, 0));
        let off = c.diff_rgba(2, 1, &[1, 2, 3, 0, 4, 9, 6, 255]).unwrap();
        assert_eq!((off.differing, off.max), (1, 4));
        assert_eq!(off.first, Some((1, 0, [4, 5, 6], [4, 9, 6])));
        assert!(c.diff_rgba(1, 2, &[0; 8]).is_err());
    }
}
