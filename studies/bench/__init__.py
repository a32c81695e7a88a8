"""``swirl bench ...``: the benchmarks (run time against error, cost against size, profiles, per engine). CGS units.

    swirl bench accuracy [--quick] [--jobs 2] [--repeats 3] [--engines dem,pymunk] [--out DIR]
    swirl bench scaling  [--quick] [--repeats 3] [--out DIR]
    swirl bench profile  [--engines dem,pymunk] [--out DIR]
    swirl bench profile-check [--out DIR]   # pymunk's overlap check: Gram matrix vs cell list
    swirl bench dem {speed,impacts,dt,all} [...]        # the reference engine's speed, impacts, dt choice
    swirl bench pymunk [--quick] [--only ...] [...]     # pymunk: speed, cost split, index x segments, dt, iterations
    swirl bench oblique [--out DIR]         # oblique-impact tables: every engine; the spring's rules
    swirl bench pymunk-wall [--only facets,toi,f] [...] # pymunk: the faceted wall and the missing time of impact
    swirl bench backend [--quick] [--no-study] [...]    # soft disks: compiled (numba) backend against numpy
    swirl bench kernel [--quick] [--ns 37,1000,10000]  # soft disks: compiled step against a minimal numba loop

Each family's committed tables live in their own folder, ``studies/results/bench/<family>/`` (accuracy,
scaling, profile, oblique, dem, pymunk, box2d, mujoco, cost, timing); a command writes there only when ``--out``
names it (otherwise into a fresh folder named for the command).

Modules: ``families`` (the vocabulary of the engines' settings families), ``workprecision``
(cost and the three kinds of error of one setting), ``impact_phases`` (the generic impact probe averaged over the
impact's phase within a step), ``accuracy`` and ``accuracy_notes`` (the accuracy
command, its CSVs, notes and figures), ``scaling``, ``profile``, ``oblique``; ``common`` (the results folder,
machine note, notes-keeping writer). The engines' own benchmarks live here too, listed by their adapters'
``Engine.benches``: ``dem``, ``backend`` and ``kernel`` (``dem_bench.py``, ``dem_backend.py``,
``kernel_bench.py`` with its yardstick ``kernel_minimal.py``), ``pymunk``,
``pymunk-wall`` and ``pymunk-cost`` (``pymunk_bench.py``, ``pymunk_wall.py``, ``pymunk_cost.py``), ``box2d``
(``box2d_bench.py``, ``box2d_bench_f.py``), ``mujoco`` (``mujoco_bench.py``); ``cost_bench`` measures every
engine's cost table (``python -m studies.bench.cost_bench``).
Every run goes through ``studies.engines``. Timings are medians of repeats made one after the other in the
same process.
"""

# Nothing is imported here: the adapters (studies/engines/) build their work-precision families from
# studies.bench.families, and a package that imported the registry would import it back through them.
# The commands are registered by studies.bench.commands.
