"""Pure core of ``fd_plant``: plant models, stepping, state space and sensor (no ROS).

* :func:`make_plant` / :class:`Plant`: one stepping API for ``one_dof``, ``quarter_car`` and
  ``full_car`` (exact discretisation, see :mod:`fd_plant.core.plant`);
* :func:`state_space`, :func:`modal_analysis`: continuous matrices and undamped modes
  (conventions in :mod:`fd_plant.core.models`);
* parameter dataclasses, :data:`PRESETS` and the flat ROS naming helpers
  (:mod:`fd_plant.core.params`);
* :class:`WorkingSpaceSensor` (:mod:`fd_plant.core.sensor`).
"""

from fd_plant.core.models import (
    N_INPUTS,
    OUTPUT_BLOCKS,
    LinearModel,
    linear_model,
    modal_analysis,
    output_names,
    p_matrix,
    state_space,
)
from fd_plant.core.params import (
    CORNER_NAMES,
    MODEL_NAMES,
    PRESETS,
    FullCarParams,
    OneDofParams,
    PlantError,
    QuarterCarParams,
    as_dict,
    flat_specs,
    flatten_nested,
    group_of,
    params_from_flat,
    static_tyre_loads,
)
from fd_plant.core.plant import Plant, PlantOutputs, discretise, make_plant
from fd_plant.core.sensor import SensorParams, WorkingSpaceSensor

__all__ = [
    'N_INPUTS', 'OUTPUT_BLOCKS', 'LinearModel', 'linear_model', 'modal_analysis',
    'output_names', 'p_matrix', 'state_space', 'CORNER_NAMES', 'MODEL_NAMES', 'PRESETS',
    'FullCarParams', 'OneDofParams', 'PlantError', 'QuarterCarParams', 'as_dict',
    'flat_specs', 'flatten_nested', 'group_of', 'params_from_flat', 'Plant', 'PlantOutputs',
    'discretise', 'make_plant', 'SensorParams', 'WorkingSpaceSensor', 'static_tyre_loads',
]
