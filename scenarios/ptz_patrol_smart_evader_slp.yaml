# Smart evaders against SLP (see ptz_patrol_smart_evader).
extends: ptz_patrol_smart_evader
name: ptz_patrol_smart_evader_slp
description: smart evaders (keep out of the watched views) against SLP, 900 s
strategy: slp
