//! The scene's declarations: `render` and `camera` (once each), named materials, lights,
//! spheres and planes, each read against its schema and kept as a checked record, within the
//! limits on lights, planes, objects and materials.

use crate::check::error::CheckError;
use crate::check::materials::{AnonymousError, CheckedMaterial};
use crate::check::schema::{
    self, LIGHT_SLOTS, MaterialValue, PlaneBlock, RenderBlock, SphereBlock,
};
use crate::check::{CheckedPlane, CheckedSphere, Checker, MaterialRef, block};
use crate::diag::closest;
use crate::scene::{Camera, RenderSettings};
use crate::source::Span;
use crate::syntax::ast::{Block, Ident};

impl<'s> Checker<'s> {
    pub(super) fn render(&mut self, block: &Block<'s>) {
        if let Some(earlier) = self.render_span {
            self.duplicate_block(block.keyword, earlier, "render");
            return;
        }
        self.render_span = Some(block.keyword);
        let read = self
            .eval()
            .block::<{ schema::RENDER.props.len() }>(block, &schema::RENDER, "`render`")
            .and_then(|slots| RenderBlock::read(&slots));
        // A faulty block keeps the defaults, so the rest is checked as if it were fine.
        let settings = match read {
            Some(b) => RenderSettings {
                width: b.width,
                height: b.height,
                samples: b.samples,
                adaptive: b.adaptive,
                max_depth: b.max_depth,
                cutoff: b.cutoff,
                epsilon: b.epsilon,
                background: b.background,
                ambient: b.ambient,
                lighting: b.lighting,
                shadows: b.shadows,
                reflections: b.reflections,
                refractions: b.refractions,
            },
            None => RenderSettings::default(),
        };
        self.out.settings = Some(settings);
    }

    fn duplicate_block(&mut self, span: Span, earlier: Span, keyword: &'static str) {
        self.report.report(CheckError::DuplicateBlock {
            keyword,
            span,
            earlier,
        });
    }

    pub(super) fn camera(&mut self, block: &Block<'s>) {
        if let Some((_, earlier)) = self.out.camera {
            self.duplicate_block(block.keyword, earlier, "camera");
            return;
        }
        let read = self
            .eval()
            .block::<{ schema::CAMERA.props.len() }>(block, &schema::CAMERA, "`camera`")
            .and_then(|slots| schema::CameraBlock::read(&slots));
        let Some(b) = read else {
            // Remember that there is a camera so "no camera" is not reported too.
            self.out.camera = Some((Camera::default(), block.keyword));
            return;
        };
        let camera = block::camera(&b, block.keyword, &mut self.report);
        let eye = b.at.eye.map_or(block.keyword, |at| at.value);
        self.out.camera = Some((camera, eye));
    }

    pub(super) fn material(&mut self, name: Ident<'s>, base: Option<Ident<'s>>, block: &Block<'s>) {
        let id = self.names.intern(name.name);
        if let Some(index) = self.names.material(id) {
            let earlier = self.materials.named[index as usize].name.span;
            self.report.report(CheckError::DuplicateMaterial {
                name: name.name.to_string(),
                span: name.span,
                earlier,
            });
            return;
        }
        let what = format!("material `{}`", name.name);
        let read = self
            .eval()
            .block::<{ schema::MATERIAL.props.len() }>(block, &schema::MATERIAL, &what)
            .and_then(|slots| schema::MaterialBlock::read(&slots));
        // Declared even if its properties had errors (with the defaults), so uses do not also
        // report it unknown.
        let Some(own) =
            read.or_else(|| schema::MaterialBlock::read(&schema::Slots::<0>::default()))
        else {
            return;
        };
        // One that starts from another is resolved when the file is done (the other may be
        // declared later).
        let material = match base {
            None => block::material(&own, block.keyword, &mut self.report),
            Some(base) => {
                let base_id = self.names.intern(base.name);
                self.names.use_as_material(base_id, None);
                crate::scene::DEFAULT_MATERIAL
            }
        };
        let index = self.materials.named.len() as u32;
        self.materials.named.push(CheckedMaterial {
            name,
            base,
            own,
            keyword: block.keyword,
            material,
        });
        self.names.infos[id as usize].material = Some(index);
    }

    pub(super) fn light(&mut self, kind: Ident<'s>, block: &Block<'s>) {
        self.saw_light = true;
        let Some(&(kind_name, schema)) = schema::LIGHT_KINDS.iter().find(|(k, _)| *k == kind.name)
        else {
            self.report.report(CheckError::UnknownLightKind {
                name: kind.name.to_string(),
                span: kind.span,
                suggestion: closest(kind.name, schema::LIGHT_KINDS.iter().map(|(k, _)| *k)),
            });
            return;
        };
        let what = format!("`light {kind_name}`");
        let Some(slots) = self.eval().block::<LIGHT_SLOTS>(block, &schema, &what) else {
            return;
        };
        let keyword = block.keyword;
        let Some((light, at)) = block::light(kind_name, &slots, keyword, &mut self.report) else {
            return;
        };
        if self.out.lights.len() as u64 >= self.max_lights {
            self.stop(CheckError::LightOverLimit {
                span: keyword,
                limit: self.max_lights,
            });
            return;
        }
        self.count_object(keyword);
        let at = at.map_or(keyword, |at| at.value);
        self.out.lights.push((light, at));
    }

    /// An object's material, its written-in-place materials kept once each. `Err` when the
    /// limit on those, or memory, was reached (reported at the object's keyword; checking
    /// stops there).
    fn material_ref(
        &mut self,
        value: Option<MaterialValue>,
        keyword: Span,
    ) -> Result<Option<MaterialRef>, ()> {
        let Some(value) = value else {
            return Ok(None);
        };
        let material = match value {
            MaterialValue::Named(id) => return Ok(Some(MaterialRef::Named(id))),
            MaterialValue::Inline(material) => material,
        };
        let problem = match self.materials.anonymous(&material, self.max_materials) {
            Ok(index) => return Ok(Some(MaterialRef::Anonymous(index))),
            Err(AnonymousError::OverLimit) => CheckError::MaterialOverLimit {
                span: keyword,
                limit: self.max_materials,
            },
            Err(AnonymousError::OutOfMemory(bytes)) => CheckError::OutOfMemory {
                span: keyword,
                what: "materials written in place",
                count: self.materials.anonymous.len() as u64,
                bytes,
            },
        };
        self.stop(problem);
        Err(())
    }

    pub(super) fn sphere(&mut self, block: &Block<'s>) {
        let read = self
            .eval()
            .block::<{ schema::SPHERE.props.len() }>(block, &schema::SPHERE, "`sphere`")
            .and_then(|slots| SphereBlock::read(&slots));
        let Some(b) = read else {
            return;
        };
        self.count_object(block.keyword);
        if self.out.spheres.len() == self.out.spheres.capacity()
            && let Err(bytes) = self.grow_spheres(block.keyword.end as usize)
        {
            self.stop(CheckError::OutOfMemory {
                span: block.keyword,
                what: "spheres",
                count: self.out.spheres.len() as u64,
                bytes,
            });
            return;
        }
        let Ok(material) = self.material_ref(b.material, block.keyword) else {
            return;
        };
        let sphere = CheckedSphere {
            center: b.center,
            radius: b.radius,
            material,
        };
        // A copy of the sphere just before it (a loop that ignores its variable): drawn once,
        // and warned, since ten million coincident spheres would make every ray test them all.
        if let Some(last) = self.out.spheres.last()
            && (last.center, last.radius, last.material) == (sphere.center, sphere.radius, material)
        {
            self.copy_of_last(0, block.keyword);
            return;
        }
        self.out.spheres.push(sphere);
        self.out.sphere_spans.push(block.keyword);
    }

    /// Counts a copy of the last sphere (`0`) or plane (`1`).
    fn copy_of_last(&mut self, which: usize, span: Span) {
        let (count, first) = &mut self.copies[which];
        *count += 1;
        first.get_or_insert(span);
    }

    /// Makes room for more spheres when the vector is full, the sphere being checked ending at
    /// byte `at`. Doubling leaves each outgrown block behind, and the allocator keeps freed
    /// memory a while, so once a sixteenth of the file is behind, the vector grows to the count
    /// projected from how far into the file this sphere is (5% over, and at most 17 times its
    /// length, since `at` is at least a sixteenth): a file of spheres allocates its final
    /// block once. An overestimate costs address space, not memory: pages never written are
    /// never resident. Before that, in loops, and wherever the projection is short, it doubles.
    /// Fails, with the bytes asked for, when the memory cannot be had.
    fn grow_spheres(&mut self, at: usize) -> Result<(), u64> {
        let len = self.out.spheres.len();
        // Inside a loop `at` stays put while the count grows: no projection there.
        let projected =
            if at > 0 && self.report.loops.is_empty() && at.saturating_mul(16) >= self.source_len {
                (len as f64 * self.source_len as f64 / at as f64 * 1.05) as usize
            } else {
                0
            };
        let target = projected.max(2 * len).max(16);
        let bytes =
            (target as u64).saturating_mul((size_of::<CheckedSphere>() + size_of::<Span>()) as u64);
        self.out
            .spheres
            .try_reserve_exact(target - len)
            .map_err(|_| bytes)?;
        self.out
            .sphere_spans
            .try_reserve_exact(target - len)
            .map_err(|_| bytes)
    }

    pub(super) fn plane(&mut self, block: &Block<'s>) {
        let read = self
            .eval()
            .block::<{ schema::PLANE.props.len() }>(block, &schema::PLANE, "`plane`")
            .and_then(|slots| PlaneBlock::read(&slots));
        let Some(b) = read else {
            return;
        };
        let Some((normal, offset)) = block::plane(&b, block.keyword, &mut self.report) else {
            return;
        };
        if self.out.planes.len() as u64 >= self.max_planes {
            self.stop(CheckError::PlaneOverLimit {
                span: block.keyword,
                limit: self.max_planes,
            });
            return;
        }
        self.count_object(block.keyword);
        let Ok(material) = self.material_ref(b.material.clone(), block.keyword) else {
            return;
        };
        if let Some(last) = self.out.planes.last()
            && (last.normal, last.offset, last.material) == (normal, offset, material)
        {
            self.copy_of_last(1, block.keyword);
            return;
        }
        self.out.planes.push(CheckedPlane {
            normal,
            offset,
            material,
            span: block.keyword,
        });
    }
}
