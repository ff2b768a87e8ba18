"""Mitsuba 3 integrator ``lucent``: volpath plus a refracted connection to delta lights.

Import this module after ``mitsuba.set_variant(...)``; it registers the plugin ``lucent``
(``<integrator type="lucent">``, parameters ``max_depth`` (-1 = unlimited), ``rr_depth``,
``hide_emitters``, ``proxy_iterations`` (default 1) and ``reentry`` (default true)).
``tools/reference.py`` selects it.

``reentry = false`` renders the light that leaves the surface once: a path that has left a
surface into the outside (reflected off it, or refracted out of a medium) ends where it meets a
surface again. What that removes is the light no real-time technique carries: interreflection
(a cheek lit by the nose, an ear by the skull) and light that crosses one part, the air and
another part (an ear's folds). Shadow rays are unchanged, and a path that meets an emitter's
surface is not cut there, so direct light keeps both of its strategies. It is not a reference
of the scene; the difference from a full render measures what the techniques leave out
(``reference.py --no-reentry``).

Why
---
Inside a medium bounded by a ``roughdielectric``, a point, spot or directional light can only be
reached by next-event estimation at a *boundary* vertex y: the path must have arrived at y along a
direction whose refraction lies in the narrow GGX transmission lobe around the light. volpath
samples that direction from the phase function at the medium vertex x before y, so it almost never
lands in the lobe (per-sample relative standard deviation ~40 on a marble slab at alpha 0.05).

Method (unbiased, two-strategy MIS)
-----------------------------------
The path family x (medium scattering) -> y (first surface along the ray, NEE there) -> delta light
is sampled by two strategies and combined with the balance heuristic:

* P, as in volpath: the direction w at x from the phase function, pdf p_P(w); free flight to y
  (transmittance by sampling); NEE to the light at y.
* B, new: choose an emitter exactly as NEE does (``Scene.sample_emitter``); if it is a delta light,
  build a *proxy boundary point*: the first surface hit on the straight segment x -> light, then
  (``proxy_iterations`` times) the hit along the smooth refraction of the light direction seen from
  x. At the proxy, with wi = direction to the light, sample the surface's transmission lobe
  (``BSDF.sample`` restricted to non-delta transmission), and use the reversed sampled direction as
  w at x, pdf p_B(w) = ``BSDF.pdf`` at the proxy. Trace x -> y along w, apply the homogeneous
  medium's transmittance exp(-sigma_t t) analytically, and do the same NEE at y.

The proxy is a deterministic function of x and the light, so p_B(w) is a proper density over
directions at x and is evaluated again for P's samples when they reach y. Both strategies take
p_B from ``BSDF.pdf`` (never from ``BSDFSample3f.pdf``: roughdielectric's sample() reports a
non-zero pdf for same-side "transmissions" whose pdf() is 0, and mixing the two biased point-lit
spheres by up to 19 % locally), and a proxy is only used where the light and x lie on opposite
sides of it. Checked against volpath (same spp budgets, 8 seeds) on a slab and on a sphere with
point, spot and directional lights at alpha 0.3 and 1.0: no difference beyond the noise. The weights are
p/(p_P + p_B) for both, so P's surface NEE keeps weight 1 wherever B cannot produce the path: when
the light is not delta, when a null surface was crossed, when y was reached after a surface vertex,
for heterogeneous media, or where the proxy is invalid. All other light transport is volpath's
(same depth and Russian roulette rules as Mitsuba's Python ``prbvolpath``, roulette cap 0.95 as in
the C++ volpath). It needs JIT (llvm_ad_*) variants to be fast: in scalar variants the Python loop
runs per sample.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi

# Non-delta transmission only: the lobe sampled at the proxy boundary point.
_LOBE_FLAGS = int(mi.BSDFFlags.GlossyTransmission) | int(mi.BSDFFlags.DiffuseTransmission)


def _has_lobe(flags):
    return (mi.has_flag(flags, mi.BSDFFlags.GlossyTransmission)
            | mi.has_flag(flags, mi.BSDFFlags.DiffuseTransmission))


def _index_spectrum(spec, idx):
    m = spec[0]
    if mi.is_rgb:
        m[idx == 1] = spec[1]
        m[idx == 2] = spec[2]
    return m


def _power_mis(a, b):
    a2 = dr.square(a)
    w = a2 / (a2 + dr.square(b))
    return dr.select(dr.isfinite(w), w, 0.0)


class LucentVolpath(mi.SamplingIntegrator):
    def __init__(self, props):
        super().__init__(props)
        max_depth = props.get("max_depth", -1)
        if max_depth < -1:
            raise ValueError("max_depth must be -1 (unlimited) or >= 0")
        self.max_depth = 0xFFFFFFFF if max_depth == -1 else int(max_depth)
        self.rr_depth = int(props.get("rr_depth", 5))
        if self.rr_depth < 0:
            raise ValueError("rr_depth must be >= 0")
        self.hide_emitters = bool(props.get("hide_emitters", False))
        self.proxy_iterations = int(props.get("proxy_iterations", 1))
        self.use_proxy = bool(props.get("proxy", True))  # False: plain volpath (for validation)
        self.reentry = bool(props.get("reentry", True))
        self.handle_null_scattering = None
        self.has_delta = None

    def aov_names(self):
        return []

    def to_string(self):
        return (f"LucentVolpath[max_depth={self.max_depth}, rr_depth={self.rr_depth}, "
                f"proxy_iterations={self.proxy_iterations}, reentry={self.reentry}]")

    def _prepare(self, scene):
        if self.handle_null_scattering is None:
            nullsc = False
            for shape in scene.shapes():
                for medium in (shape.interior_medium(), shape.exterior_medium()):
                    if medium is not None and not medium.is_homogeneous():
                        nullsc = True
            self.handle_null_scattering = nullsc
            self.has_delta = self.use_proxy and any(mi.has_flag(e.flags(), mi.EmitterFlags.Delta)
                                 for e in scene.emitters())

    # ------------------------------------------------------------------ proxy lobe
    def _proxy(self, scene, p, time, emitter, active):
        """Proxy boundary point for (x = p, emitter): (valid, si with wi = to the light).

        Valid only where the surface has a non-delta transmission lobe and the light and x lie
        on opposite sides of it (roughdielectric's sample() can return a non-zero pdf for
        same-side directions whose pdf() is 0; such a lobe must never be used)."""

        def usable(si, mask):
            dsl, _ = emitter.sample_direction(si, mi.Point2f(0.5), mask)
            side = mi.Frame3f.cos_theta(si.to_local(dsl.d)) * mi.Frame3f.cos_theta(
                si.to_local(p - si.p))
            ok = mask & si.is_valid() & _has_lobe(si.bsdf().flags()) & (dsl.pdf > 0) & (side < 0)
            return ok, dsl

        active = mi.Bool(active)
        it = dr.zeros(mi.Interaction3f)
        it.p = p
        it.time = time
        ds, _ = emitter.sample_direction(it, mi.Point2f(0.5), active)
        ray = mi.Ray3f(p, ds.d, time)
        ray.maxt = ds.dist * (1.0 - mi.math.ShadowEpsilon)
        si = scene.ray_intersect(ray, active)
        valid, dsl = usable(si, active)
        ctx = mi.BSDFContext(mi.TransportMode.Radiance, _LOBE_FLAGS, 0xFFFFFFFF)
        for _ in range(self.proxy_iterations):
            # Refine: the first hit along the smooth refraction of the light direction.
            wi = si.to_local(dsl.d)
            si_t = mi.SurfaceInteraction3f(si)
            si_t.wi = wi
            # The lobe's eta: any transmission sample reports it in bs.eta.
            bs, _ = si.bsdf().sample(ctx, si_t, 0.5, mi.Point2f(0.5), valid)
            ok = valid & (bs.pdf > 0) & (bs.eta != 1.0)
            cos_i = mi.Frame3f.cos_theta(wi)
            _, cos_t, _, eta_ti = mi.fresnel(cos_i, dr.select(cos_i >= 0, bs.eta, dr.rcp(bs.eta)))
            look = -si.to_world(mi.refract(wi, cos_t, eta_ti))
            si2 = scene.ray_intersect(mi.Ray3f(p, look, time), ok)
            ok2, dsl2 = usable(si2, ok)
            si[ok2] = si2
            dsl[ok2] = dsl2
        si.wi = si.to_local(dsl.d)
        return valid, si

    def _sample_proxy_direction(self, scene, p, time, emitter, u1, u2, active):
        """Strategy B's direction at x = p: (d, p_B(d), valid). p_B comes from pdf(), the function
        strategy P evaluates (_proxy_pdf), so the two MIS weights always sum to one."""
        valid, si = self._proxy(scene, p, time, emitter, active)
        ctx = mi.BSDFContext(mi.TransportMode.Radiance, _LOBE_FLAGS, 0xFFFFFFFF)
        bsdf = si.bsdf()
        bs, _ = bsdf.sample(ctx, si, u1, u2, valid)
        valid &= bs.pdf > 0
        pdf = bsdf.pdf(ctx, si, bs.wo, valid)
        valid &= pdf > 0
        return -si.to_world(bs.wo), dr.select(valid, pdf, 0.0), valid

    def _proxy_pdf(self, scene, p, time, emitter, d, active):
        """p_B(d): density of direction d at x = p under the proxy-lobe strategy."""
        valid, si = self._proxy(scene, p, time, emitter, active)
        ctx = mi.BSDFContext(mi.TransportMode.Radiance, _LOBE_FLAGS, 0xFFFFFFFF)
        pdf = si.bsdf().pdf(ctx, si, si.to_local(-d), valid)
        return dr.select(valid, pdf, 0.0)

    # ------------------------------------------------------------- transmittance
    @dr.syntax
    def _transmittance(self, scene, sampler, ref, ds, medium, channel, active):
        """Transmittance from ref to ds.p through null surfaces and media (ratio tracking)."""
        active = mi.Bool(active)
        medium = dr.select(active, medium, dr.zeros(mi.MediumPtr))
        ray = ref.spawn_ray_to(ds.p)
        max_dist = mi.Float(ray.maxt)
        total_dist = mi.Float(0.0)
        si = dr.zeros(mi.SurfaceInteraction3f)
        needs_intersection = mi.Bool(True)
        transmittance = mi.Spectrum(1.0)
        while active:
            remaining = max_dist - total_dist
            ray.maxt = remaining
            active &= remaining > 0.0
            needs_intersection &= active
            si[needs_intersection] = scene.ray_intersect(ray, needs_intersection)
            needs_intersection &= False

            active_medium = active & (medium != None)  # noqa: E711 (Dr.Jit pointer test)
            active_surface = active & ~active_medium

            mei = medium.sample_interaction(ray, sampler.next_1d(active_medium), channel,
                                            active_medium)
            mei.t[active_medium & (si.t < mei.t)] = dr.inf
            tr_mult = mi.Spectrum(1.0)
            homog = active_medium & medium.is_homogeneous()
            mei.t[homog] = dr.minimum(remaining, si.t)
            tr_mult[homog] = medium.transmittance_eval_pdf(mei, si, homog)[0]
            mei.t[homog] = dr.inf

            escaped = active_medium & ~mei.is_valid()
            active_medium &= mei.is_valid()
            ray.o[active_medium] = mei.p
            si.t[active_medium] = si.t - mei.t
            tr_mult[active_medium] *= mei.sigma_n / mei.combined_extinction

            active_surface |= escaped
            active_surface &= si.is_valid() & ~active_medium
            bsdf = si.bsdf(ray)
            tr_mult[active_surface] *= bsdf.eval_null_transmission(si, active_surface)
            transmittance *= tr_mult

            ray[active_surface] = si.spawn_ray(mi.Vector3f(ray.d))
            ray.maxt = remaining
            needs_intersection |= active_surface
            active &= (active_medium | active_surface) & dr.any(transmittance != 0.0)
            total_dist[active] += dr.select(active_medium, mei.t, si.t)
            has_trans = active_surface & si.is_medium_transition()
            medium[has_trans] = si.target_medium(ray.d)
        return transmittance

    # -------------------------------------------------------------------- sample
    @dr.syntax
    def sample(self, scene, sampler, ray, medium=None, active=True):
        self._prepare(scene)
        handle_null = self.handle_null_scattering
        has_delta = self.has_delta
        ray = mi.Ray3f(ray)
        depth = mi.UInt32(0)
        L = mi.Spectrum(0.0)
        throughput = mi.Spectrum(1.0)
        eta = mi.Float(1.0)
        active = mi.Bool(active)
        si = dr.zeros(mi.SurfaceInteraction3f)
        needs_intersection = mi.Bool(True)
        last_scatter_event = dr.zeros(mi.Interaction3f)
        last_scatter_direction_pdf = mi.Float(1.0)
        medium = dr.zeros(mi.MediumPtr) if medium is None else mi.MediumPtr(medium)
        valid_ray = mi.Bool(False)
        specular_chain = mi.Bool(True)
        # Proxy-strategy state: the last real vertex was a homogeneous-medium scattering event at
        # prev_p, and the ray has not crossed a surface since.
        prev_medium = mi.Bool(False)
        prev_p = mi.Point3f(0.0)
        # The path has left a surface into the outside (only tracked with reentry = false).
        left = mi.Bool(False)
        reentry = self.reentry

        channel = mi.UInt32(0)
        if mi.is_rgb:
            n_ch = dr.size_v(mi.Spectrum)
            channel = mi.UInt32(dr.minimum(n_ch * sampler.next_1d(active), n_ch - 1))

        while active:
            active &= dr.any(throughput != 0.0)

            # Russian roulette (as volpath: cap 0.95, from depth > rr_depth)
            q = dr.minimum(dr.max(throughput) * dr.square(eta), 0.95)
            perform_rr = depth > self.rr_depth
            active &= (sampler.next_1d(active) < q) | ~perform_rr
            throughput[perform_rr] = throughput * dr.rcp(q)

            active_medium = active & (medium != None)  # noqa: E711
            active_surface = active & ~active_medium

            # ---------------------------------------------------- medium events
            u = sampler.next_1d(active_medium)
            mei = medium.sample_interaction(ray, u, channel, active_medium)
            ray.maxt[active_medium & medium.is_homogeneous() & mei.is_valid()] = mei.t
            intersect = needs_intersection & active_medium
            si[intersect] = scene.ray_intersect(ray, intersect)
            needs_intersection &= ~active_medium
            mei.t[active_medium & (si.t < mei.t)] = dr.inf

            tr, free_flight_pdf = medium.transmittance_eval_pdf(mei, si, active_medium)
            tr_pdf = _index_spectrum(free_flight_pdf, channel)
            weight = mi.Spectrum(1.0)
            weight[active_medium] *= dr.select(tr_pdf > 0.0, tr / tr_pdf, 0.0)

            escaped_medium = active_medium & ~mei.is_valid()
            active_medium &= mei.is_valid()

            act_null_scatter = mi.Bool(False)
            scatter_prob = mi.Float(1.0)
            if handle_null:
                scatter_prob = dr.mean(mei.sigma_t / mei.combined_extinction)
                act_null_scatter = (sampler.next_1d(active_medium) >= scatter_prob) & active_medium
                weight[act_null_scatter] *= mei.sigma_n / (1 - scatter_prob)
            act_medium_scatter = ~act_null_scatter & active_medium

            depth[act_medium_scatter] += 1
            last_scatter_event[act_medium_scatter] = mei

            active &= depth < self.max_depth
            act_medium_scatter &= active
            if handle_null:
                ray.o[act_null_scatter] = mei.p
                si.t[act_null_scatter] = si.t - mei.t
                prev_medium[act_null_scatter] = False

            weight[act_medium_scatter] *= mei.sigma_s / scatter_prob
            throughput *= weight

            phase_ctx = mi.PhaseFunctionContext(sampler)
            phase = mei.medium.phase_function()
            phase[~act_medium_scatter] = dr.zeros(mi.PhaseFunctionPtr)

            # ------------------------------------------------ surface events
            active_surface |= escaped_medium
            intersect = active_surface & needs_intersection
            si[intersect] = scene.ray_intersect(ray, intersect)
            if not reentry:
                # A surface met again after leaving one: the path ends here. An emitter's
                # surface is not cut: hitting it is how BSDF sampling finds an area light (its
                # share of the direct light under MIS), and the path is not lit by it again.
                again = active_surface & si.is_valid() & left & (si.emitter(scene) == None)  # noqa: E711
                active_surface &= ~again
                active &= ~again

            count_direct = (active_surface & (depth == 0)) | specular_chain
            emitter = si.emitter(scene)
            active_e = active_surface & (emitter != None)  # noqa: E711
            if self.hide_emitters:
                active_e &= depth != 0
            ds = mi.DirectionSample3f(scene, si, last_scatter_event)
            emitter_pdf = scene.pdf_emitter_direction(last_scatter_event, ds, active_e)
            emitted = emitter.eval(si, active_e)
            contrib = dr.select(count_direct, throughput * emitted,
                                throughput * _power_mis(last_scatter_direction_pdf, emitter_pdf)
                                * emitted)
            L[active_e] += contrib

            active_surface &= si.is_valid()
            ctx = mi.BSDFContext()
            bsdf = si.bsdf(ray)

            # ------------------------------------------------ emitter sampling
            active_e_surface = (active_surface & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
                                & (depth + 1 < self.max_depth))
            sample_emitters = mei.medium.use_emitter_sampling()
            specular_chain &= ~act_medium_scatter
            specular_chain |= act_medium_scatter & ~sample_emitters
            active_e_medium = act_medium_scatter & sample_emitters
            active_e = active_e_surface | active_e_medium

            ref = dr.zeros(mi.Interaction3f)
            ref[active_e_medium] = mei
            ref[active_e_surface] = si
            ds, emitter_val = scene.sample_emitter_direction(ref, sampler.next_2d(active_e),
                                                             False, active_e)
            invalid = ds.pdf == 0.0
            emitter_val[invalid] = 0.0
            active_e &= ~invalid
            nee_medium = dr.select(active_e, medium, dr.zeros(mi.MediumPtr))
            nee_medium[active_e_surface & si.is_medium_transition()] = si.target_medium(ds.d)
            emitter_val *= self._transmittance(scene, sampler, ref, ds, nee_medium, channel,
                                               active_e)

            bsdf_val, bsdf_pdf = bsdf.eval_pdf(ctx, si, si.to_local(ds.d), active_e_surface)
            phase_val, phase_pdf = phase.eval_pdf(phase_ctx, mei, ds.d, active_e_medium)
            nee_weight = dr.select(active_e_surface, bsdf_val, phase_val)
            nee_dir_pdf = dr.select(ds.delta, 0.0, dr.select(active_e_surface, bsdf_pdf, phase_pdf))
            mis = _power_mis(ds.pdf, nee_dir_pdf)

            # Strategy P's share of x -> y -> delta light (balance heuristic against B).
            if has_delta:
                mis_p = active_e_surface & prev_medium & ds.delta
                p_b = self._proxy_pdf(scene, prev_p, ray.time, ds.emitter, ray.d, mis_p)
                mis[mis_p] = dr.select(p_b > 0, last_scatter_direction_pdf
                                       / (last_scatter_direction_pdf + p_b), 1.0)
            L[active_e] += throughput * nee_weight * mis * emitter_val

            # Strategy B at a homogeneous-medium vertex x: refracted connection via the proxy lobe.
            if has_delta:
                act_b = act_medium_scatter & medium.is_homogeneous() & (depth + 1 < self.max_depth)
                idx, e_weight, _ = scene.sample_emitter(sampler.next_1d(act_b), act_b)
                emitter_b = dr.gather(mi.EmitterPtr, scene.emitters_dr(), idx, act_b)
                act_b &= mi.has_flag(emitter_b.flags(), mi.EmitterFlags.Delta)
                d_b, pdf_b, ok_b = self._sample_proxy_direction(
                    scene, mei.p, ray.time, emitter_b, sampler.next_1d(act_b),
                    sampler.next_2d(act_b), act_b)
                act_b &= ok_b
                ph_b_val, ph_b_pdf = phase.eval_pdf(phase_ctx, mei, d_b, act_b)
                ray_b = mei.spawn_ray(d_b)
                si_b = scene.ray_intersect(ray_b, act_b)
                act_b &= si_b.is_valid()
                bsdf_b = si_b.bsdf(ray_b)
                act_b &= mi.has_flag(bsdf_b.flags(), mi.BSDFFlags.Smooth)
                ds_b, spec_b = emitter_b.sample_direction(si_b, sampler.next_2d(act_b), act_b)
                act_b &= ds_b.pdf > 0
                med_b = dr.select(si_b.is_medium_transition(), si_b.target_medium(ds_b.d), medium)
                t_b = self._transmittance(scene, sampler, si_b, ds_b, med_b, channel, act_b)
                f_b = bsdf_b.eval(ctx, si_b, si_b.to_local(ds_b.d), act_b)
                tr_b = dr.exp(-mei.sigma_t * si_b.t)
                contrib_b = (throughput * ph_b_val * tr_b * f_b * spec_b * t_b * e_weight
                             / (pdf_b + ph_b_pdf))
                L[act_b] += contrib_b

            # ------------------------------------------------ phase sampling
            valid_ray |= act_medium_scatter
            wo, phase_weight, phase_pdf = phase.sample(phase_ctx, mei,
                                                       sampler.next_1d(act_medium_scatter),
                                                       sampler.next_2d(act_medium_scatter),
                                                       act_medium_scatter)
            act_medium_scatter &= phase_pdf > 0.0
            throughput[act_medium_scatter] *= phase_weight
            ray[act_medium_scatter] = mei.spawn_ray(wo)
            needs_intersection |= act_medium_scatter
            last_scatter_direction_pdf[act_medium_scatter] = phase_pdf
            prev_p[act_medium_scatter] = mei.p
            prev_medium[act_medium_scatter] = medium.is_homogeneous()
            prev_medium[active_surface] = False

            # ------------------------------------------------ BSDF sampling
            bs, bsdf_weight = bsdf.sample(ctx, si, sampler.next_1d(active_surface),
                                          sampler.next_2d(active_surface), active_surface)
            active_surface &= bs.pdf > 0
            throughput[active_surface] *= bsdf_weight
            eta[active_surface] *= bs.eta
            ray[active_surface] = si.spawn_ray(si.to_world(bs.wo))
            needs_intersection |= active_surface
            non_null = active_surface & ~mi.has_flag(bs.sampled_type, mi.BSDFFlags.Null)
            depth[non_null] += 1
            last_scatter_event[non_null] = si
            last_scatter_direction_pdf[non_null] = bs.pdf
            valid_ray |= non_null
            specular_chain |= non_null & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            specular_chain &= ~(active_surface & mi.has_flag(bs.sampled_type, mi.BSDFFlags.Smooth))
            has_trans = active_surface & si.is_medium_transition()
            medium[has_trans] = si.target_medium(ray.d)
            if not reentry:
                left |= active_surface & (medium == None)  # noqa: E711
            active &= active_surface | active_medium

        return L, valid_ray, []


mi.register_integrator("lucent", lambda props: LucentVolpath(props))
