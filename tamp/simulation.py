"""What every domain's physics simulation shares (Drake): the verdict value, contact materials, and the
contact forces of a simulated state by body pair. Each domain builds its own plant (`Domain.simulate`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    ProximityProperties,
    RoleAssign,
)
from pydrake.multibody.plant import CoulombFriction

__all__ = ["PhysicsResult", "contact_properties", "set_contact_properties", "contact_forces", "body_of_geometry"]


@dataclass(eq=False)
class PhysicsResult:
    """What a simulated execution says: success, why not, where the objects ended, how long it took."""

    success: bool
    reason: str
    final_poses: dict  # object name -> 4x4 pose at the end of the run
    sim_time_s: float
    wall_s: float
    frames: list = field(default_factory=list)  # (t, WorldState) sampled along the run, for viz
    max_contact_n: float = 0.0  # the largest contact force the verdict counted against the robot


def contact_properties(friction: tuple[float, float], *, dissipation: float, point_stiffness: float,
                       compliant_modulus: float | None = None, rigid: bool = False,
                       resolution_hint: float = 0.01) -> ProximityProperties:
    """Proximity properties of a contact material: (static, dynamic) friction, Hunt-Crossley dissipation
    (s/m), point-contact stiffness (N/m), and optionally compliant (modulus, Pa) or rigid hydroelastic."""
    p = ProximityProperties()
    AddContactMaterial(dissipation=dissipation, point_stiffness=point_stiffness,
                       friction=CoulombFriction(*friction), properties=p)
    if compliant_modulus is not None:
        AddCompliantHydroelasticProperties(resolution_hint=resolution_hint, hydroelastic_modulus=compliant_modulus,
                                           properties=p)
    elif rigid:
        AddRigidHydroelasticProperties(resolution_hint=resolution_hint, properties=p)
    return p


def set_contact_properties(scene_graph, plant, body, props: ProximityProperties) -> None:
    """Give every collision geometry of `body` these proximity properties (before the diagram is built)."""
    for gid in plant.GetCollisionGeometriesForBody(body):
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def body_of_geometry(plant, scene_graph, geometry_id):
    """The BodyIndex of the body a geometry belongs to."""
    return plant.GetBodyFromFrameId(scene_graph.model_inspector().GetFrameId(geometry_id)).index()


def contact_forces(plant, scene_graph, plant_context, bodies: dict | None = None) -> list[tuple]:
    """(BodyIndex A, BodyIndex B, |force| in N) of every point-pair and hydroelastic contact now; `bodies`,
    when given, caches each geometry's body across calls (a monitor that runs every step passes one)."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    bodies = {} if bodies is None else bodies

    def body(gid):
        found = bodies.get(gid)
        if found is None:
            found = bodies[gid] = body_of_geometry(plant, scene_graph, gid)
        return found

    pairs = []
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        pairs.append((info.bodyA_index(), info.bodyB_index(), float(np.linalg.norm(info.contact_force()))))
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        pairs.append((body(s.id_M()), body(s.id_N()), float(np.linalg.norm(info.F_Ac_W().translational()))))
    return pairs
