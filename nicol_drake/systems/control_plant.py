"""The controller's model of NICOL: :func:`make_control_plant`, a continuous ``MultibodyPlant``
of NICOL alone with one actuator per arm joint.

The NICOL URDF declares no transmissions, so the simulated plant has no actuators, while Drake's
``InverseDynamicsController`` needs a fully actuated model: it gets this plant instead.
"""

from __future__ import annotations

from ..resources import NICOL_URDF_URL, configure_parser
from ..robot import ARM_JOINT_NAMES


def make_control_plant():
    """A continuous ``MultibodyPlant`` of NICOL alone with one actuator per arm joint (for the
    inverse-dynamics controller; the URDF itself declares no transmissions)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant


    plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    configure_parser(parser)
    parser.AddModelsFromUrl(NICOL_URDF_URL)
    for name in ARM_JOINT_NAMES:
        plant.AddJointActuator(f"{name}_actuator", plant.GetJointByName(name))
    plant.Finalize()
    return plant
