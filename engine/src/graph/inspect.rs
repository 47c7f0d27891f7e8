//! Human-readable views of a compiled graph: Graphviz DOT and a barrier listing.

use std::collections::HashMap;
use std::fmt::Write as _;

use ash::vk;

use super::barrier::{BarrierBatch, ImageBarrier};
use super::builder::ResourceKind;
use super::compile::CompiledGraph;
use super::resource::ResourceId;

/// Escapes a string for a double-quoted DOT id.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

/// Short layout names keep edge labels readable.
fn layout_name(l: vk::ImageLayout) -> String {
    let s = format!("{l:?}");
    s.trim_end_matches("_OPTIMAL").to_owned()
}

fn image_barrier_label(b: &ImageBarrier) -> String {
    if b.old_layout != b.new_layout {
        format!(
            "{} → {}",
            layout_name(b.old_layout),
            layout_name(b.new_layout)
        )
    } else {
        format!("sync {:?} → {:?}", b.src_stage, b.dst_stage)
    }
}

impl CompiledGraph {
    /// Graphviz DOT: passes are boxes (culled ones grey and dashed), resource versions
    /// ellipses (imported ones double-bordered), edges read/write, and each pass's
    /// barriers label the edges of the resources they concern. Render with `dot -Tsvg`.
    pub fn to_dot(&self) -> String {
        let mut s = String::from("digraph render_graph {\n  rankdir=LR;\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontname=\"Helvetica\", fontsize=8];\n");
        for (pi, p) in self.passes.iter().enumerate() {
            let (label, style) = match p.position {
                Some(pos) => (
                    format!("#{pos} {}", p.name),
                    "style=filled, fillcolor=\"#dbe8ff\"",
                ),
                None => (
                    format!("{} (culled)", p.name),
                    "style=\"filled,dashed\", fillcolor=\"#eeeeee\", color=grey, fontcolor=grey40",
                ),
            };
            let _ = writeln!(
                s,
                "  p{pi} [shape=box, label=\"{}\", {style}];",
                esc(&label)
            );
        }
        // Resource-version nodes that any pass mentions.
        let mut nodes: Vec<(ResourceId, u32)> = Vec::new();
        for p in &self.passes {
            for a in &p.accesses {
                if a.version > 0
                    || self.resources[a.resource.0 as usize].imported.is_some()
                    || a.new_version.is_none()
                {
                    nodes.push((a.resource, a.version));
                }
                if let Some(v) = a.new_version {
                    nodes.push((a.resource, v));
                }
            }
        }
        nodes.sort_by_key(|&(r, v)| (r.0, v));
        nodes.dedup();
        for &(r, v) in &nodes {
            let info = &self.resources[r.0 as usize];
            let kind = match info.kind {
                ResourceKind::Image(_) => "",
                ResourceKind::Buffer(_) => " (buffer)",
            };
            let extra = if info.imported.is_some() {
                ", peripheries=2"
            } else {
                ""
            };
            let _ = writeln!(
                s,
                "  r{}_v{v} [shape=ellipse, label=\"{} v{v}{kind}\"{extra}];",
                r.0,
                esc(&info.name)
            );
        }
        for (pi, p) in self.passes.iter().enumerate() {
            let barriers: Option<&BarrierBatch> = p
                .position
                .and_then(|pos| self.schedule.get(pos as usize))
                .map(|sp| &sp.barriers);
            let mut labels: HashMap<u32, Vec<String>> = HashMap::new();
            if let Some(b) = barriers {
                for ib in &b.images {
                    labels
                        .entry(ib.resource.0)
                        .or_default()
                        .push(image_barrier_label(ib));
                }
                for bb in &b.buffers {
                    labels
                        .entry(bb.resource.0)
                        .or_default()
                        .push(format!("sync {:?} → {:?}", bb.src_stage, bb.dst_stage));
                }
            }
            let culled = if p.position.is_none() {
                ", color=grey"
            } else {
                ""
            };
            for a in &p.accesses {
                let r = a.resource.0;
                // Each barrier is printed once, on the first edge of its resource.
                let label = labels.remove(&r).map(|l| l.join("\\n")).unwrap_or_default();
                let label = format!(
                    "{:?}{}{}",
                    a.access,
                    if label.is_empty() { "" } else { "\\n" },
                    esc_keep_newlines(&label)
                );
                let input = a.version > 0
                    || self.resources[r as usize].imported.is_some()
                    || a.new_version.is_none();
                match a.new_version {
                    Some(v) => {
                        if input {
                            let _ = writeln!(
                                s,
                                "  r{r}_v{} -> p{pi} [style=dotted{culled}];",
                                a.version
                            );
                        }
                        let _ = writeln!(s, "  p{pi} -> r{r}_v{v} [label=\"{label}\"{culled}];");
                    }
                    None => {
                        let _ = writeln!(
                            s,
                            "  r{r}_v{} -> p{pi} [label=\"{label}\"{culled}];",
                            a.version
                        );
                    }
                }
            }
        }
        s.push_str("}\n");
        s
    }

    /// Text listing of every barrier, pass by pass in schedule order, then the trailing
    /// batch, the culled passes and the memory plan summary.
    pub fn barrier_dump(&self) -> String {
        let mut s = String::new();
        let name = |r: ResourceId| self.resources[r.0 as usize].name.as_str();
        let dump_batch = |s: &mut String, b: &BarrierBatch| {
            if b.is_empty() {
                s.push_str("  (no barriers)\n");
            }
            for m in &b.memory {
                let _ = writeln!(
                    s,
                    "  memory: {:?}/{:?} -> {:?}/{:?}",
                    m.src_stage, m.src_access, m.dst_stage, m.dst_access
                );
            }
            for ib in &b.images {
                let _ = writeln!(
                    s,
                    "  image `{}` {}: {:?} -> {:?}, {:?}/{:?} -> {:?}/{:?}",
                    name(ib.resource),
                    ib.range,
                    ib.old_layout,
                    ib.new_layout,
                    ib.src_stage,
                    ib.src_access,
                    ib.dst_stage,
                    ib.dst_access
                );
            }
            for bb in &b.buffers {
                let _ = writeln!(
                    s,
                    "  buffer `{}`: {:?}/{:?} -> {:?}/{:?}",
                    name(bb.resource),
                    bb.src_stage,
                    bb.src_access,
                    bb.dst_stage,
                    bb.dst_access
                );
            }
        };
        for (pos, sp) in self.schedule.iter().enumerate() {
            let _ = writeln!(s, "pass #{pos} `{}`:", self.passes[sp.pass.0 as usize].name);
            dump_batch(&mut s, &sp.barriers);
            if let Some(r) = &sp.rendering {
                for a in r.color_attachments.iter().chain(r.depth_attachment.iter()) {
                    let _ = writeln!(
                        s,
                        "  attachment `{}` {}: {:?} load {:?} store {:?}{}",
                        name(a.resource),
                        a.range,
                        a.layout,
                        a.load_op,
                        a.store_op,
                        a.resolve
                            .map(|t| format!(" resolve -> `{}`", name(t.resource)))
                            .unwrap_or_default()
                    );
                }
            }
        }
        s.push_str("end of graph:\n");
        dump_batch(&mut s, &self.final_barriers);
        for &c in &self.culled {
            let _ = writeln!(s, "culled `{}`", self.passes[c.0 as usize].name);
        }
        let _ = writeln!(
            s,
            "memory: {} bytes in {} heap(s), {} without aliasing",
            self.memory.aliased_bytes,
            self.memory.heaps.len(),
            self.memory.unaliased_bytes
        );
        s
    }
}

/// Escapes for DOT but keeps the `\n` line separators already inserted.
fn esc_keep_newlines(s: &str) -> String {
    s.split("\\n").map(esc).collect::<Vec<_>>().join("\\n")
}
