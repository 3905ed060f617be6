//! Template-topology bodies of sampled subjects: the exactly registered meshes that models
//! are learned from and evaluated on.

use super::sampler::Subject;
use super::template::Template;
use crate::error::Result;
use crate::geometry::Vec3;
use crate::makehuman::assets::Assets;
use crate::makehuman::body::ReducedRig;
use crate::makehuman::wheel::Wheel;
use crate::model::skeleton::skin;
use crate::model::TemplateRig;
use std::path::Path;

/// Template vertex count used for every model and fixture.
pub const TEMPLATE_VERTICES: usize = 6500;

/// The loaded assets, the reduced rig and the template.
/// Vertex or joint positions of one body (mm).
pub type Meshes = Vec<Vec3>;

pub struct Generator {
    pub assets: Assets,
    pub rig: ReducedRig,
    pub template: Template,
}

impl Generator {
    /// Open the wheel at `wheel`, load the assets and build the template.
    pub fn load(wheel: &Path) -> Result<Generator> {
        let mut w = Wheel::open(wheel)?;
        let assets = Assets::load(&mut w)?;
        let rig = ReducedRig::new(&assets)?;
        let template = Template::build(&assets, &rig, TEMPLATE_VERTICES)?;
        Ok(Generator {
            assets,
            rig,
            template,
        })
    }

    /// A subject's body in template topology (T vertices, mm), in its sampled posture when
    /// `posed`, else in the rest A-pose.
    pub fn template_body(&self, s: &Subject, posed: bool) -> Result<Vec<Vec3>> {
        let body = s.body(&self.assets, &self.rig)?;
        if !posed {
            return Ok(self.template.restrict(&body.positions));
        }
        // Posed at full resolution, then restricted: the template's midpoint vertices stay on
        // the posed surface.
        let rest: Vec<f64> = body
            .positions
            .iter()
            .flat_map(|p| p.iter().copied())
            .collect();
        let full = skin(
            &body.skeleton(),
            &self.rig.weights,
            &rest,
            &body.joints,
            &s.pose(),
        );
        Ok(self.template.restrict(&full))
    }

    /// Rest-posture template bodies of many subjects (`Vec<Vec3>` each) with their rig joint centres (25
    /// release joints, mm, the body's frame), in parallel.
    pub fn template_bodies_with_joints(
        &self,
        subjects: &[Subject],
    ) -> Result<(Vec<Meshes>, Vec<Meshes>)> {
        use rayon::prelude::*;
        let both: Vec<(Vec<Vec3>, Vec<Vec3>)> = subjects
            .par_iter()
            .map(|s| {
                let body = s.body(&self.assets, &self.rig)?;
                Ok((self.template.restrict(&body.positions), body.joints))
            })
            .collect::<Result<_>>()?;
        Ok(both.into_iter().unzip())
    }

    /// Template bodies of many subjects, in parallel.
    pub fn template_bodies(&self, subjects: &[Subject], posed: bool) -> Result<Vec<Vec<Vec3>>> {
        self.template_bodies_reporting(subjects, posed, &crate::progress::Quiet)
    }

    /// [`Generator::template_bodies`], each finished body reported to `progress`.
    pub fn template_bodies_reporting(
        &self,
        subjects: &[Subject],
        posed: bool,
        progress: &dyn crate::progress::Progress,
    ) -> Result<Vec<Vec<Vec3>>> {
        use rayon::prelude::*;
        progress.begin("generate bodies", subjects.len());
        let out = subjects
            .par_iter()
            .map(|s| {
                let b = self.template_body(s, posed);
                let outcome = match &b {
                    Ok(_) => "ok".to_string(),
                    Err(e) => format!("FAILED: {e}"),
                };
                progress.item(&s.id, &outcome);
                b
            })
            .collect();
        progress.end();
        out
    }

    /// The template's topology, weights, landmarks and regions, for learning.
    pub fn template_rig(&self) -> TemplateRig {
        TemplateRig {
            faces: self.template.faces.clone(),
            weights: self.template.weights.clone(),
            landmarks: self.template.landmarks.clone(),
            regions: self.template.regions.clone(),
        }
    }
}
