"""Object discovery: the supporting table, depth-seeded GrabCut, preferred-object selection and metrics.

```python
from rtg.detect import GrabCutDiscovery, Query, select
dets = GrabCutDiscovery().discover(obs.rgb, obs.depth, obs.K, rng=0)   # rgb may be None
target = select(dets, Query(color="red"))
result = GrabCutDiscovery().run(rgb, depth, K, rng=0)   # never raises for the image's content
result.table, result.reason                             # the table (plane, mask, extent, hull) or why not
```
"""

from rtg.detect.discovery import DiscoveryConfig, DiscoveryResult, GrabCutDiscovery
from rtg.detect.geometry import Plane, fit_table_plane
from rtg.detect.metrics import (
    PRF,
    Matching,
    boundary_prf,
    iou_matrix,
    mask_iou,
    masks_from_labels,
    match_masks,
    overlap_prf,
)
from rtg.detect.query import Query, select
from rtg.detect.table import TableEstimate, find_supporting_table
from rtg.detect.types import Detection

__all__ = [
    "GrabCutDiscovery",
    "DiscoveryConfig",
    "DiscoveryResult",
    "Detection",
    "Query",
    "select",
    "Plane",
    "TableEstimate",
    "find_supporting_table",
    "fit_table_plane",
    "mask_iou",
    "iou_matrix",
    "match_masks",
    "Matching",
    "overlap_prf",
    "boundary_prf",
    "PRF",
    "masks_from_labels",
]
