from ._gearlab import (
    HealthModel as HealthModel,
    __version__ as __version__,
    analyze as analyze,
    condition_metrics as condition_metrics,
    difference as difference,
    envelope as envelope,
    image_periods as image_periods,
    read as read,
    regular as regular,
    residual as residual,
    run_campaign as run_campaign,
    simulate as simulate,
    stiffness as stiffness,
    tach_pulses as tach_pulses,
    tachorpm as tachorpm,
    tsa as tsa,
)
import os
from typing import Any, Dict, Union

def load_campaign(out: Union[str, os.PathLike[str]]) -> Dict[str, Any]: ...
