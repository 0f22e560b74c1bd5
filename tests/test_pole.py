"""The pole: profiles, and the MuJoCo geometry built from them measured by ray casts."""

import mujoco
import numpy as np
import pytest

from snake_gym.pole import PoleProfile


def surface_radius(profile: PoleProfile, heights, n_dirs=7):
    """Radius of the built pole at each height: rays cast horizontally from 1 m out towards the axis."""
    pole_assets, pole_geoms = profile.mjcf()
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
            radii.append(1.0 - dist)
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
