# Table 5.3, static column: each rig held on one top-importance square.
extends: ptz_patrol_rlp
name: ptz_patrol_static
description: two PTZ rigs each held on one important square, 6 evaders, 900 s
strategy: static
