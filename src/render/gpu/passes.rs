//! The passes of one frame, recorded in order: the shadow map, the lit radiance, then
//! the full-screen passes (the motion smear, the lens's distortion, the bloom's two
//! quarter-resolution passes), the sensor's compute pass, then the copy of its output for
//! the readback. A frame drawn in windows draws each pass but the shadow map once per
//! window, in its scissor (`super::windows`), and the sensor each window's tiles.

use super::kernels::TILE_PX;
use super::pipelines::{Kernels, Pipelines};
use super::targets::{LitPipelines, Targets};
use super::windows::{Rect, WindowScissors};
use std::ops::Range;

/// What the passes of one frame draw with.
pub(super) struct PassInputs<'a> {
    pub pipelines: &'a Pipelines,
    pub kernels: &'a Kernels,
    pub targets: &'a Targets,
    pub vertices: &'a wgpu::Buffer,
    /// The vertices that cast shadows (the bodies); those before them only receive them.
    pub casters: Range<u32>,
    /// The lit pipelines of this frame (still, or moving).
    pub lit: &'a LitPipelines,
    /// The printed target's face (among the casters), which its own pipeline draws.
    pub print: Option<Range<u32>>,
    /// The pegs (among the casters), which the brushed lit pipeline draws.
    pub pegs: Range<u32>,
    /// Where the casters' shadows can fall on the surfaces that only receive them
    /// (`super::shadowed`): those surfaces are drawn with the shadow lookup only there.
    pub shadowed: &'a [Rect],
    /// The whole frame.
    pub whole: Rect,
    /// Whether anything smears during the exposure (the motion pass and its target).
    pub moves: bool,
    /// Whether any light goes over full scale into a halo (the bloom passes).
    pub blooms: bool,
    /// The distortion's passes, when the lens distorts.
    pub distortion: Option<DistortionPasses<'a>>,
    /// The windows to draw, with their scissors in each pass; `None` for the whole frame.
    pub windows: Option<&'a [WindowScissors]>,
    /// What the sensor pass draws (`super::windows::sensor_rects`), as its windows'
    /// buffer holds it.
    pub sensor_rects: &'a [[u32; 4]],
}

/// The distortion pass, and the pass that draws its map first where the targets do not
/// hold this lens's map yet.
pub(super) struct DistortionPasses<'a> {
    pub pass: &'a wgpu::RenderPipeline,
    pub map: Option<&'a wgpu::RenderPipeline>,
}

/// Which of a window's scissors a pass draws in.
type Scissor = fn(&WindowScissors) -> Rect;

/// Runs `draw` once per window of `frame` in its `scissor`, or once for a whole frame.
fn in_windows(
    pass: &mut wgpu::RenderPass,
    frame: &PassInputs,
    scissor: Scissor,
    draw: impl Fn(&mut wgpu::RenderPass),
) {
    match frame.windows {
        None => draw(pass),
        Some(windows) => {
            for w in windows {
                let r = scissor(w);
                if r.x1 > r.x && r.y1 > r.y {
                    r.apply(pass);
                    draw(pass);
                }
            }
        }
    }
}

/// Records every pass of `frame`.
pub(super) fn encode(enc: &mut wgpu::CommandEncoder, frame: &PassInputs) {
    let (t, k) = (frame.targets, frame.kernels);
    shadow(enc, frame);
    lit(enc, frame);
    // The later passes read the lit radiance, the motion pass's output, or the
    // distortion's.
    let mut src = usize::from(frame.moves);
    if frame.moves {
        motion(enc, frame);
    }
    if let Some(distortion) = &frame.distortion {
        if let Some(map) = distortion.map {
            // The whole map, whatever the windows: later frames read all of it.
            let target = [cleared_colour(None, &t.distortion_map_view)];
            let mut pass = begin(enc, "distortion map", &target, None);
            pass.set_pipeline(map);
            pass.set_bind_group(0, &t.distortion_map_bind, &[]);
            pass.draw(0..3, 0..1);
        }
        let (view, bind) = (&t.distorted_view, &t.distort_binds[src]);
        full_screen(enc, frame, "distort", view, distortion.pass, bind, |w| {
            w.upstream
        });
        src = 2;
    }
    if frame.blooms {
        bloom_down(enc, frame, src);
        // At the least radius the block average and the bilinear read are the blur.
        if k.halo.len() > 1 {
            bloom_blur(enc, frame);
        }
    }
    // The halo the sensor reads: blurred, or the block means themselves.
    let halo_read = usize::from(k.halo.len() == 1);
    sensor(enc, frame, src, halo_read);
    t.readback.copy(enc);
}

/// A depth attachment cleared to the far plane; `store` for one a later pass samples.
fn cleared_depth(
    view: &wgpu::TextureView,
    store: wgpu::StoreOp,
) -> Option<wgpu::RenderPassDepthStencilAttachment<'_>> {
    Some(wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Clear(1.0),
            store,
        }),
        stencil_ops: None,
    })
}

/// A colour attachment cleared to black: `view`, or `msaa` resolved into it.
fn cleared_colour<'a>(
    msaa: Option<&'a wgpu::TextureView>,
    view: &'a wgpu::TextureView,
) -> Option<wgpu::RenderPassColorAttachment<'a>> {
    let (view, resolve_target) = match msaa {
        Some(m) => (m, Some(view)),
        None => (view, None),
    };
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
            store: wgpu::StoreOp::Store,
        },
    })
}

fn begin<'a>(
    enc: &'a mut wgpu::CommandEncoder,
    label: &str,
    color_attachments: &[Option<wgpu::RenderPassColorAttachment>],
    depth_stencil_attachment: Option<wgpu::RenderPassDepthStencilAttachment>,
) -> wgpu::RenderPass<'a> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments,
        depth_stencil_attachment,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// The key light's depth of the shadow casters.
fn shadow(enc: &mut wgpu::CommandEncoder, frame: &PassInputs) {
    let t = frame.targets;
    let depth = cleared_depth(&t.shadow_view, wgpu::StoreOp::Store);
    let mut pass = begin(enc, "shadow", &[], depth);
    pass.set_pipeline(&frame.pipelines.shadow);
    pass.set_bind_group(0, &frame.pipelines.shadow_bind, &[]);
    pass.set_vertex_buffer(0, frame.vertices.slice(..));
    pass.draw(frame.casters.clone(), 0..1);
}

/// The linear radiance, and when something moves each pixel's smear.
fn lit(enc: &mut wgpu::CommandEncoder, frame: &PassInputs) {
    let t = frame.targets;
    let targets = [
        cleared_colour(t.msaa_view.as_ref(), &t.radiance_view),
        cleared_colour(t.msaa_smear_view.as_ref(), &t.smear_view),
    ];
    let depth = cleared_depth(&t.depth_view, wgpu::StoreOp::Discard);
    let moves = usize::from(frame.moves);
    let mut pass = begin(enc, "lit", &targets[..1 + moves], depth);
    pass.set_bind_group(0, &t.lit_bind, &[]);
    pass.set_vertex_buffer(0, frame.vertices.slice(..));
    let lit = frame.lit;
    let casters = frame.casters.clone();
    // The surfaces that only receive shadows.
    let receivers = 0..casters.start;
    // The casters but the pegs and the print's face, which their own pipelines draw.
    let print = frame.print.clone().unwrap_or(0..0);
    let plain = gaps(casters.clone(), &mut [frame.pegs.clone(), print]);
    // Each window in turn (its scissor), or the whole frame.
    let clips: Vec<Rect> = match frame.windows {
        None => vec![frame.whole],
        Some(windows) => windows.iter().map(|w| w.upstream).collect(),
    };
    for clip in clips.into_iter().filter(|c| c.x1 > c.x && c.y1 > c.y) {
        clip.apply(&mut pass);
        // Nearest first (the pegs, the other bodies, then the scenery), so that early
        // depth tests spare the shading of hidden surfaces.
        if !frame.pegs.is_empty() {
            pass.set_pipeline(&lit.brushed);
            pass.draw(frame.pegs.clone(), 0..1);
        }
        pass.set_pipeline(&lit.plain);
        for r in &plain {
            pass.draw(r.clone(), 0..1);
        }
        if !receivers.is_empty() {
            // With the lookup where shadows can fall, then without it everywhere at a
            // depth test of less: a pixel drawn first keeps what it got (the same
            // surface is as near, not nearer), the others get what the lookup would
            // give them.
            for r in frame.shadowed.iter().filter_map(|r| r.intersection(&clip)) {
                r.apply(&mut pass);
                pass.draw(receivers.clone(), 0..1);
            }
            clip.apply(&mut pass);
            pass.set_pipeline(&lit.unshadowed);
            pass.draw(receivers.clone(), 0..1);
        }
        if let (Some(face), Some(pipeline)) = (&frame.print, &lit.print) {
            pass.set_pipeline(pipeline);
            pass.draw(face.clone(), 0..1);
        }
    }
}

/// The parts of `outer` outside every one of `holes`, in order.
fn gaps(outer: Range<u32>, holes: &mut [Range<u32>]) -> Vec<Range<u32>> {
    holes.sort_by_key(|h| h.start);
    let mut parts = Vec::new();
    let mut from = outer.start;
    for h in holes.iter().filter(|h| !h.is_empty()) {
        let (start, end) = (h.start.clamp(from, outer.end), h.end.clamp(from, outer.end));
        if start > from {
            parts.push(from..start);
        }
        from = from.max(end);
    }
    if outer.end > from {
        parts.push(from..outer.end);
    }
    parts
}

/// One full-screen triangle drawn by `pipeline` into `target` (in each window's
/// `scissor` when the frame is drawn in windows).
fn full_screen(
    enc: &mut wgpu::CommandEncoder,
    frame: &PassInputs,
    label: &str,
    target: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    bind: &wgpu::BindGroup,
    scissor: Scissor,
) {
    let mut pass = begin(enc, label, &[cleared_colour(None, target)], None);
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind, &[]);
    in_windows(&mut pass, frame, scissor, |pass| pass.draw(0..3, 0..1));
}

/// The radiance smeared along image x by each moving pixel's smear.
fn motion(enc: &mut wgpu::CommandEncoder, frame: &PassInputs) {
    let t = frame.targets;
    let pipeline = &frame.pipelines.motion;
    full_screen(
        enc,
        frame,
        "motion",
        &t.moved_view,
        pipeline,
        &t.motion_bind,
        |w| w.upstream,
    );
}

/// The block means of the over-range light of the radiance `src` (lit, or moved).
fn bloom_down(enc: &mut wgpu::CommandEncoder, frame: &PassInputs, src: usize) {
    let t = frame.targets;
    let pipeline = &frame.pipelines.down;
    full_screen(
        enc,
        frame,
        "bloom down",
        &t.halo_views[1],
        pipeline,
        &t.down_binds[src],
        |w| w.halo,
    );
}

/// The block means blurred into the halo.
fn bloom_blur(enc: &mut wgpu::CommandEncoder, frame: &PassInputs) {
    let t = frame.targets;
    let pipeline = &frame.kernels.blur;
    full_screen(
        enc,
        frame,
        "bloom blur",
        &t.halo_views[0],
        pipeline,
        &t.blur_bind,
        |w| w.halo,
    );
}

/// The lens blur and the sensor's response to the radiance `src` and the halo
/// `halo_read` (blurred, or the block means), into the 8-bit output: one invocation a
/// tile, 8 x 8 tiles a workgroup, the dispatch's z a window.
fn sensor(enc: &mut wgpu::CommandEncoder, frame: &PassInputs, src: usize, halo_read: usize) {
    let t = frame.targets;
    if frame.windows.is_some() {
        // Black outside the windows.
        enc.clear_buffer(&t.readback.grey, 0, None);
    }
    let Some(groups) = frame
        .sensor_rects
        .iter()
        .map(|&[x0, y0, x1, y1]| {
            let tiles = |a: u32, b: u32| (b - (a & !(TILE_PX - 1))).div_ceil(TILE_PX);
            [tiles(x0, x1).div_ceil(8), tiles(y0, y1).div_ceil(8)]
        })
        .reduce(|a, b| [a[0].max(b[0]), a[1].max(b[1])])
    else {
        return;
    };
    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("sensor"),
        timestamp_writes: None,
    });
    pass.set_pipeline(&frame.kernels.sensor[usize::from(frame.windows.is_some())]);
    pass.set_bind_group(0, &t.sensor_binds[src][halo_read], &[]);
    pass.dispatch_workgroups(groups[0], groups[1], frame.sensor_rects.len() as u32);
}

#[cfg(test)]
mod tests {
    use super::gaps;

    #[test]
    fn the_plain_draws_leave_out_the_pegs_and_the_print_and_nothing_else() {
        assert_eq!(
            gaps(10..100, &mut [20..40, 60..70]),
            vec![10..20, 40..60, 70..100]
        );
        assert_eq!(gaps(10..100, &mut [60..70, 10..40]), vec![40..60, 70..100]);
        assert_eq!(gaps(10..100, &mut [40..40, 100..100]), vec![10..100]);
        assert_eq!(
            gaps(10..100, &mut [0..50, 50..200]),
            Vec::<std::ops::Range<u32>>::new()
        );
        assert_eq!(
            gaps(10..10, &mut [10..10, 0..5]),
            Vec::<std::ops::Range<u32>>::new()
        );
    }
}
