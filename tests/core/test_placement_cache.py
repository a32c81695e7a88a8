"""numba's disk cache of the placement's compiled FIRE loop (reference_dem/relax.py) cannot outlive the code it
compiles in from another file: numba checks a cached function's own file only, so relax.py names the hash of
cells._close_pairs_loop, and an edit of the one without the other fails here (it was a comment's request only:
an edited pair search left the old one cached in every relaxation, a silently other placement)."""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path

from reference_dem import cells, relax


def test_the_relaxation_cache_names_the_pair_search_it_compiles_in():
    digest = hashlib.sha256(inspect.getsource(cells._close_pairs_loop).encode()).hexdigest()[:16]
    text = Path(relax.__file__).read_text()
    assert f"# cells._close_pairs_loop sha256: {digest}\n" in text, (
        f"cells._close_pairs_loop changed: write its new hash {digest} in reference_dem/relax.py's comment "
        "(numba's cache of relax._fire_loop would keep the old search compiled in)")
