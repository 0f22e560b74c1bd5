"""The pole: profiles, and the MuJoCo geometry built from them measured by ray casts."""

import mujoco
import numpy as np
import pytest

from snake_gym.pole import PoleProfile


def surface_radius(profile: PoleProfile, heights, n_dirs=7, primitive="capsule"):
    """Radius of the built pole at each height: rays cast horizontally from 1 m out towards the axis (0 where
    a ray hits nothing)."""
    pole_assets, pole_geoms = profile.mjcf(primitive)
    xml = (f'<mujoco><default><default class="pole"><geom/></default></default><asset>{pole_assets}</asset>'
           f'<worldbody>{pole_geoms}</worldbody></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geomid = np.zeros(1, dtype=np.int32)
    out = []
    for z in heights:
        radii = []
        for a in np.linspace(0, 2 * np.pi, n_dirs, endpoint=False) + 0.1:  # not exactly at a mesh vertex
            direction = np.array([np.cos(a), np.sin(a), 0.0])
            dist = mujoco.mj_ray(m, d, np.array([0, 0, z]) + direction, -direction, None, 1, -1, geomid)
            radii.append(1.0 - dist if dist >= 0 else 0.0)
        out.append(radii)
    return np.array(out)


@pytest.mark.parametrize("profile", [
    PoleProfile.constant(0.10),
    PoleProfile.step(0.10, 0.05, 1.0),
    PoleProfile.step(0.05, 0.10, 1.0, shoulder_m=0.05),
    PoleProfile.taper(0.15, 0.05, 0.5, 1.5),
], ids=["constant", "narrowing", "widening", "taper"])
def test_built_pole_has_the_profile_diameter(profile):
    heights = np.array([0.1, 0.7, 0.99, 1.01, 1.02, 1.03, 1.2, 1.45, 2.0])
    radii = surface_radius(profile, heights)
    expected = profile.diameter_at(heights) / 2
    # Cylinders exactly; frustum meshes are 48-gons whose flat sides touch the nominal circle.
    np.testing.assert_allclose(radii, expected[:, None] * np.ones_like(radii), rtol=0.0025, atol=1e-5)
    assert np.all(radii >= expected[:, None] - 1e-6)  # never inside the nominal surface


def test_profile_interpolates_and_validates():
    taper = PoleProfile.taper(0.10, 0.05, 1.0, 2.0)
    assert taper.diameter_at(1.5) == pytest.approx(0.075)
    assert taper.diameter_at(0.5) == pytest.approx(0.10) and taper.diameter_at(2.2) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="strictly increase"):
        PoleProfile((0.0, 1.0, 1.0), (0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="inside the pole"):
        PoleProfile.taper(0.1, 0.05, 2.0, 3.0)


PROFILES = [PoleProfile.constant(0.10), PoleProfile.step(0.10, 0.05, 1.0), PoleProfile.step(0.05, 0.10, 1.0),
            PoleProfile.taper(0.15, 0.05, 0.5, 1.5),
            PoleProfile((0.0, 0.6, 0.62, 0.64, 2.5), (0.1, 0.1, 0.12, 0.1, 0.1))]  # a bump: widens, then narrows


@pytest.mark.parametrize("profile", PROFILES, ids=["constant", "narrowing", "widening", "taper", "bump"])
def test_capsule_and_cylinder_poles_are_the_same_solid(profile):
    """Capsules' caps are hidden (under the ground, in a wider neighbour, or in a cylinder end piece): rays
    from the side and from above and below find the same surface as the all-cylinder pole."""
    heights = np.concatenate([np.linspace(0.001, profile.top_m - 0.001, 400), [profile.top_m + 0.01]])
    for z0, z1 in zip(profile.height_m[:-1], profile.height_m[1:]):  # both sides of every knot, and its caps
        # (not exactly at a knot, where a horizontal ray grazes the edges of two pieces and may miss both)
        heights = np.concatenate([heights, [z0 + 1e-4, z1 - 1e-4, z0 + 0.0123, z1 - 0.0123, z1 + 0.0123]])
    heights = np.clip(heights, 1e-4, profile.top_m + 0.01)
    np.testing.assert_allclose(surface_radius(profile, heights),
                               surface_radius(profile, heights, primitive="cylinder"), atol=1e-9)
    xml = {p: '<mujoco><default><default class="pole"><geom/></default></default><asset>{}</asset>'
              '<worldbody>{}</worldbody></mujoco>'.format(*profile.mjcf(p)) for p in ("capsule", "cylinder")}
    tops = []
    for p in ("capsule", "cylinder"):  # vertical rays down onto the top, at several radii
        m = mujoco.MjModel.from_xml_string(xml[p])
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        tops.append([mujoco.mj_ray(m, d, np.array([x, 0.0, 3.0]), np.array([0.0, 0, -1]), None, 1, -1,
                                   np.zeros(1, dtype=np.int32)) for x in np.linspace(0.0, 0.08, 17)])
    np.testing.assert_allclose(tops[0], tops[1], atol=1e-9)


def test_constant_stretches_are_capsules_where_nothing_else_is_needed():
    types = {}
    for p in ("capsule", "cylinder"):
        assets, geoms = PoleProfile.step(0.10, 0.05, 1.0).mjcf(p)
        types[p] = [g.split('type="')[1].split('"')[0] for g in geoms.splitlines()]
    assert types["cylinder"] == ["cylinder", "mesh", "cylinder"]
    # 10 cm: capsule + end piece under the narrowing shoulder; 5 cm: capsule (cap inside the shoulder) + top piece
    assert types["capsule"] == ["capsule", "cylinder", "mesh", "capsule", "cylinder"]
    with pytest.raises(ValueError, match="primitive"):
        PoleProfile.constant(0.1).mjcf("box")
