"""What a delamination run's flags and --params tables resolve to, each checked against the
others: the material, the parameters, the substrate map, the interface (the adhesion law,
the disorder and its defects) and the loading.  Every refusal is a UsageError naming the
flag or key, before anything is written; the lattice's anchors are built once by the
caller and passed in as ``lattice`` (anchors, box)."""
import dataclasses

import numpy as np

from ..model.params import Params
from ..studies.disorder import Disorder
from ..studies.loading import Schedule
from . import checks
from .checks import UsageError
from .paramfile import COHESIVE_FLAGS, DISORDER_DESTS, DISORDER_FLAGS, read_param_tables
from .scene_def import DelaminationScene

__all__ = ["with_param_file", "material", "loading", "loaded_params", "substrate", "interface", "check_scales",
           "UNIT_RANGE"]


def with_param_file(scene: DelaminationScene, args) -> tuple:
    """The scene with the seed and stage-1 changes of ``--params``, its parameter changes,
    its [substrate_map], [cohesive] and [disorder] tables (and [loading] in file_changes'
    key "_loading")."""
    if args.params is None:
        return scene, {}, {}, {}, {}
    try:
        found = read_param_tables(args.params)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return (dataclasses.replace(scene, seed=dataclasses.replace(scene.seed, **found["seed"]),
                                stage1=dataclasses.replace(scene.stage1, **found["stage1"])),
            {**found["params"], **({"_loading": found["loading"]} if found["loading"] else {})},
            found["substrate_map"], found["cohesive"], found["disorder"])


def substrate(args, table: dict, params: Params, lattice: tuple, scene_map: dict | None = None):
    """(the substrate map, its per-node arrays) of the flags and the [substrate_map]
    table (flags win), read and resampled here, before anything is written; ``lattice`` the
    run's (anchors, box)."""
    given = {"file": args.substrate_map, "f_max": args.map_f_max, "k_h": args.map_k_h,
             "resample": args.map_resample, "gamma": args.map_gamma}
    spec = {**(scene_map or {}), **table, **{k: v for k, v in given.items() if v is not None}}
    if not spec:
        return None, {}
    if "file" not in spec:
        raise UsageError("--map-f-max, --map-k-h, --map-gamma and --map-resample need --substrate-map FILE")
    from ..studies.substrate import SubstrateMap

    for key, flag in (("f_max", "--map-f-max"), ("k_h", "--map-k-h"), ("gamma", "--map-gamma"),
                      ("resample", "--map-resample")):
        if key in spec:  # name what gave the value: the flag, or the [substrate_map] table of --params
            where = flag if given[key] is not None else f"[substrate_map] {key}"
            try:
                alone = SubstrateMap(file=spec["file"], **{"f_max": (0.0, 0.0), key: spec[key]})
            except (ValueError, TypeError) as exc:
                raise UsageError(f"{where}: {exc}") from None
            if key == "k_h":
                for end in alone.k_h:
                    checks.k_h(where, end, params.k_s)
    try:
        substrate = SubstrateMap(**spec)
        anchors, box = lattice
        arrays = {**substrate.arrays(anchors, box), "map": substrate.values(anchors, box)}
    except (ValueError, TypeError) as exc:
        raise UsageError(str(exc)) from None
    return substrate, arrays  # "map": the map's values, drawn in greys on the attached film


def _cohesive(args, table: dict, params: Params, substrate_arrays: dict, material=None, units=None):
    """The cohesive law of --adhesion cohesive, its flags and the [cohesive] table of
    --params (flags win), checked against the run's f_max and k_h; None for the threshold
    law (whose flags and table must then be absent).  A --material runs the cohesive law
    unless --adhesion threshold is given: Gamma (and Gamma_II or lambda where the film
    gives them) are the film's, in the model's units (no calibration), unless the flags
    give them."""
    from ..model.laws.cohesive import CohesiveLaw

    given = {k: getattr(args, k) for k in COHESIVE_FLAGS if getattr(args, k) is not None}
    if material is not None and args.adhesion != "threshold":  # the film's own law (its default), under the flags
        spec = material.cohesive_spec(units)
        shear = ("gamma_ii", "rule", "lam", "eta")
        if any(k in given for k in shear):  # the flags' shear part wins over the film's
            spec = {"gamma": spec["gamma"]}
        elif len(spec) > 1:  # the film's shear part replaces a scene's own
            table = {k: v for k, v in table.items() if k not in shear}
        given = {**spec, **given}
    adhesion = args.adhesion or ("cohesive" if table or material is not None else "threshold")
    if adhesion == "threshold" and "gamma" in substrate_arrays:
        raise UsageError("--map-gamma (a substrate map's Gamma) is the cohesive law's: give --adhesion cohesive")
    if adhesion == "threshold":
        if given:
            name, value = next(iter(given.items()))
            raise UsageError(f"{COHESIVE_FLAGS[name]}={value!r} is the cohesive law's: give --adhesion cohesive")
        if table:
            raise UsageError("--adhesion threshold excludes the [cohesive] table of --params")
        return None
    spec = {**table, **given}
    if "gamma" not in spec:
        raise UsageError("--adhesion cohesive needs --gamma G (Gamma_I, the work of separation per area, units of "
                         "k_s), gamma in the [cohesive] table of --params, or a --material")
    try:
        law = CohesiveLaw(**spec)
    except (ValueError, TypeError) as exc:
        where = "--params [cohesive]" if table and not given else "--adhesion cohesive"
        raise UsageError(f"{where}: {exc}") from None
    f_max = substrate_arrays.get("f_max")
    k_h = substrate_arrays.get("k_h")
    worst_f = params.f_max if f_max is None else float(np.max(f_max[np.isfinite(f_max)], initial=params.f_max))
    worst_k = params.k_h if k_h is None else float(np.max(k_h, initial=params.k_h))
    try:
        law.check(worst_f, worst_k, params.l0)
    except ValueError as exc:
        raise UsageError(f"--adhesion cohesive: {exc}") from None
    _check_gamma_map(law, substrate_arrays, params, "--map-gamma")
    return law


def _check_gamma_map(law, substrate_arrays: dict, params: Params, where: str) -> None:
    """Each node's Gamma (a map's, or a disorder's) against the onset energy at its f_max."""
    gamma = substrate_arrays.get("gamma")
    if gamma is None:
        return
    f_max = substrate_arrays.get("f_max")
    f = np.full(gamma.shape, params.f_max) if f_max is None else f_max
    live = np.isfinite(f) & (f > 0)
    need = law.snap_ratio(f[live], params.l0) * law.gamma / gamma[live]
    if need.size and need.max() >= 1.0:
        worst = int(np.argmax(need))
        raise UsageError(f"{where}: Gamma = {gamma[live][worst]:.4g} on the map would snap at its f_max = "
                         f"{f[live][worst]:.4g}; the map's Gamma must be >= "
                         f"{gamma[live][worst] * need[worst] * 1.0001:.4g} there")


def loaded_params(scene, args, file_changes: dict, params, loading, material, end_tau: float) -> Params:
    """The run's Params (a material's, or the scene's with the changes; eps: the schedule's
    start), and a schedule's every strain checked against the time step."""
    try:
        params = params or _params(scene, args, {**file_changes, **({"eps": loading.start} if loading else {})})
        if loading is not None:
            from ..model.integrators import check_time_step

            for _, e in loading.points:
                check_time_step(params.replace(eps=e))
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if loading is not None and material is not None:
        raise UsageError("--eps-schedule changes the mismatch strain that --material fixes: give one of them")
    if loading is not None:
        try:
            loading.times(end_tau)
        except ValueError as exc:
            raise UsageError(f"--eps-every: {exc}") from None
    return params


def interface(args, scene, params: Params, lattice: tuple, cohesive_table: dict, disorder_table: dict,
              substrate_arrays: dict, material, units):
    """(the cohesive law, the disorder, its defects, the per-node arrays with the disorder in
    them): the interface of the run, the scene's own cohesive law under --params' and the flags'."""
    if scene.cohesive and args.adhesion != "threshold":
        base = dict(scene.cohesive)
        rule = args.rule or cohesive_table.get("rule")
        if rule is not None and rule != base.get("rule", "bk"):  # another rule: the scene's own constants go
            for key in ("lam", "eta", "gamma_ii"):
                base.pop(key, None)
        cohesive_table = {**base, **cohesive_table}
    disorder, field = _disorder(args, {**(scene.disorder or {}), **disorder_table}, params, lattice)
    substrate_arrays = _disordered(disorder, field, params, substrate_arrays, ("f_max", "k_h"))
    cohesive = _cohesive(args, cohesive_table, params, substrate_arrays, material, units)
    defects = _defects(disorder, scene, lattice, args.seed)
    if disorder is not None and "gamma" in disorder.on:
        substrate_arrays = _disordered(disorder, field, params, substrate_arrays, ("gamma",), cohesive)
        _check_gamma_map(cohesive, substrate_arrays, params, "--disorder-on gamma")
    return cohesive, disorder, defects, substrate_arrays


def compliance(args, scene, params: Params, cohesive, box: tuple) -> tuple:
    """(the model's substrate of --substrate-model and its flags, or None: rigid; the film's
    starting roughness): the scene's own under the flags; UsageError naming the flag (also
    where the wrinkles would be shorter than the lattice resolves, or longer than ``box``)."""
    from ..model.substrate import WinklerSubstrate
    from ..studies.wrinkles import closed_form_wavelength, half_space_for

    own = dict(scene.substrate_model or {})
    model = args.substrate_model or own.get("model", "rigid")
    given = {flag: value for flag, value in (("--k-z", args.k_z), ("--modulus-ratio", args.modulus_ratio),
                                             ("--nu-s", args.nu_s), ("--roughness", args.roughness))
             if value is not None}
    allowed = {"rigid": (), "winkler": ("--k-z", "--roughness"),
               "half-space": ("--modulus-ratio", "--nu-s", "--roughness")}[model]
    for flag, value in given.items():
        if flag not in allowed:
            raise UsageError(f"{flag}={value!r} is for another --substrate-model than {model!r}"
                             + (f" (this one takes {', '.join(allowed)})" if allowed else ""))
    if model == "rigid":
        return None, 0.0
    if cohesive is not None:
        raise UsageError(f"--substrate-model {model}: the cohesive law holds to the rigid substrate only; add "
                         "--adhesion threshold")
    roughness = args.roughness if args.roughness is not None else own.get("roughness", 1e-3)
    checks.positive("--roughness", roughness)
    checks.at_most("--roughness", roughness, 0.1, "a roughness for the wrinkles to grow from, not a shape")
    try:
        if model == "winkler":
            k_z = args.k_z if args.k_z is not None else own.get("k_z")
            if k_z is None:
                raise UsageError("--substrate-model winkler needs --k-z (the normal spring per node)")
            substrate = WinklerSubstrate(k_z)
        else:
            ratio = args.modulus_ratio if args.modulus_ratio is not None else own.get("modulus_ratio", 300.0)
            nu_s = args.nu_s if args.nu_s is not None else own.get("nu_s", 0.5)
            checks.positive("--modulus-ratio", ratio)
            if not (isinstance(nu_s, (int, float)) and 0 <= nu_s <= 0.5):
                raise UsageError(f"--nu-s={nu_s!r} is out of range: the half-space's Poisson ratio in [0, 0.5]")
            substrate = half_space_for(params, ratio, nu_s)
        substrate.check(params, 0, 0)
    except ValueError as exc:
        flag = "--k-z" if model == "winkler" else "--modulus-ratio"
        raise UsageError(f"{flag}: {exc}") from None
    lam = closed_form_wavelength(params, substrate)
    if lam > min(box):
        flag, value = ("--k-z", args.k_z) if model == "winkler" else ("--modulus-ratio", args.modulus_ratio)
        raise UsageError(f"{flag}={value if value is not None else 'the scene default'}: the film would wrinkle at "
                         f"{lam:.4g} l0, longer than the box ({min(box):.4g} l0 across): give a larger --size or a "
                         "stiffer substrate")
    return substrate, float(roughness)


def loading(args, table: dict, file_changes: dict):
    """The Schedule of --eps-schedule and --eps-every (or [loading]; flags win), or None."""
    from ..studies.loading import parse_points

    if args.eps_schedule is None and not table:
        if args.eps_every is not None:
            raise UsageError(f"--eps-every={args.eps_every!r} is --eps-schedule's: give --eps-schedule with it")
        return None
    try:
        spec = dict(table)
        if args.eps_schedule is not None:
            spec["points"] = parse_points(args.eps_schedule)
        if args.eps_every is not None:
            spec["every"] = args.eps_every
        if "points" not in spec:
            raise ValueError("[loading] needs points = [[tau, eps], ...]")
        schedule = Schedule(**spec)
    except (ValueError, TypeError) as exc:
        where = "--eps-every" if args.eps_every is not None and "every" in str(exc) else (
            "--eps-schedule" if args.eps_schedule is not None else "--params [loading]")
        raise UsageError(f"{where}: {exc}") from None
    if args.eps is not None or "eps" in file_changes:
        raise UsageError(f"--eps={args.eps!r} and --eps-schedule exclude each other: the schedule's first point "
                         "is the strain" if args.eps is not None else
                         "--params eps and a schedule exclude each other: the schedule's first point is the strain")
    return schedule


def _disorder(args, table: dict, params: Params, lattice: tuple):
    """(the Disorder of the flags and the [disorder] table (flags win), its field of factors
    per node or None); (None, None) without one."""
    given = {k: getattr(args, DISORDER_DESTS[k]) for k in DISORDER_FLAGS}
    given = {k: (tuple(v) if isinstance(v, list) else v) for k, v in given.items() if v is not None}
    spec = {**table, **given}
    if not spec:
        return None, None
    try:
        disorder = Disorder(**spec)
    except (ValueError, TypeError) as exc:
        key = str(exc).split("=")[0].split()[0]
        flag = DISORDER_FLAGS.get(key, "[disorder]") if key in given else f"--params [disorder] {key}"
        raise UsageError(f"{flag}: {exc}") from None
    anchors, box = lattice
    half = 0.5 * box[0]  # half the box's side along x: size x spacing
    if disorder.spread > 0 and disorder.length > half:
        raise UsageError(f"{DISORDER_FLAGS['length']}={disorder.length!r} is out of range: at most half the box "
                         f"({half:.4g} l0), or the field is one lump")
    if disorder.spread <= 0:
        return disorder, None
    from ..studies.disorder import factors, gaussian_field, rng_of

    g = gaussian_field(anchors, box, disorder.length, rng_of(args.seed), params.substrate_spacing)
    if disorder.distribution == "normal" and np.min(1.0 + disorder.spread * g) < 0:
        raise UsageError(f"{DISORDER_FLAGS['spread']}={disorder.spread!r} is out of range with the normal distribution: "
                         f"1 + S g falls to {np.min(1.0 + disorder.spread * g):.3g} on this field, a negative "
                         f"{', '.join(disorder.on)}; use S <= {0.99 / -np.min(g):.3g} or the lognormal distribution")
    return disorder, factors(g, disorder.spread, disorder.distribution)


def _disordered(disorder, field, params: Params, arrays: dict, quantities, law=None) -> dict:
    """The substrate's per-node arrays with the disorder's factors on ``quantities`` (a map's
    values, or the run's own, times the field)."""
    if disorder is None or field is None:
        return arrays
    out = dict(arrays)
    for q in quantities:
        if q not in disorder.on:
            continue
        if q == "gamma" and law is None:
            raise UsageError("--disorder-on gamma is the cohesive law's Gamma: give --adhesion cohesive")
        base = arrays.get(q, law.gamma if q == "gamma" else getattr(params, q))
        out[q] = np.asarray(base, dtype=float) * field
    return out


def _defects(disorder, scene, lattice: tuple, seed: int) -> tuple:
    """The disorder's defects (Seeds like the scene's), drawn from their own stream of the run's
    seed; each must detach a node and all of them leave the film attached somewhere."""
    if disorder is None or disorder.defects <= 0:
        return ()
    from ..studies.disorder import defect_seeds, rng_of

    anchors, box = lattice
    found = [d for d in defect_seeds(disorder, box, rng_of(seed, stream=1), scene.seed) if d.mask(anchors, box).any()]
    union = scene.seed.mask(anchors, box)
    for d in found:
        union |= d.mask(anchors, box)
    if union.all():
        raise UsageError(f"--defects={disorder.defects!r}: the defects and the seed cover the whole lattice; "
                         "use fewer or smaller ones")
    return tuple(found)


def material(args, file_changes: dict, scene: DelaminationScene):
    """(material, its params, its units) of --material, or Nones; UsageError if it cannot be used.
    A material that fixes no lattice constant runs on the lattice of
    ``Material.on_lattice_of(scene.params)``: its blisters as many l0 wide as the scene's."""
    if args.material is None:
        return None, None, None
    from ..materials import load

    given = [flag for flag, v in (("--eps", args.eps), ("--k-h", args.k_h), ("--f-max", args.f_max),
                                  ("--literal", args.literal or None)) if v is not None]
    given += [f"--params {k}" for k in file_changes]
    if given:
        raise UsageError(f"--material sets the film's parameters: it excludes {', '.join(given)}")
    try:
        material = load(args.material)
        if material.lattice_constant is None:
            material = material.on_lattice_of(scene.params)
        params, units = material.to_params()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    peak = material.cohesive_f_max(units)
    if peak is not None and args.adhesion != "threshold":  # the cohesive law's peak force: the film's strength
        params = params.replace(f_max=peak)
    return material, params, units


def _params(scene: DelaminationScene, args, file_changes: dict) -> Params:
    from ..model.integrators import check_time_step

    changes = dict(file_changes)
    changes.update({k: v for k, v in (("eps", args.eps), ("k_h", args.k_h), ("f_max", args.f_max)) if v is not None})
    params = (scene.literal_params if args.literal else scene.params).replace(**changes)
    if args.k_h is not None:
        checks.k_h("--k-h", args.k_h, params.k_s)
    check_scales(params, "--params " if file_changes else "")
    check_time_step(params)
    return params


#: The range of k_s and l0 (the units of force and length) a run accepts: f32 fields hold
#: forces ~ k_s l0 and energies ~ k_s l0^2, which beyond it overflow or lose their digits.
UNIT_RANGE = (1e-6, 1e6)


def check_scales(params: Params, where: str = "") -> None:
    """k_s and l0 within :data:`UNIT_RANGE`, k_h at most checks.MAX_K_H k_s."""
    lo, hi = UNIT_RANGE
    for name in ("k_s", "l0"):
        value = getattr(params, name)
        if not lo <= value <= hi:
            raise UsageError(f"{where}{name}={value!r} is out of range: {lo:g} to {hi:g} (the unit of "
                             f"{'force' if name == 'k_s' else 'length'}; f32 fields overflow beyond it)")
    checks.k_h(f"{where}k_h", params.k_h, params.k_s)
