-- wrk script: POST /v1/plan on a prepared scene (SCENE_ID from the environment).
-- wrk -t2 -c32 -d20s -s scripts/wrk-plan.lua http://127.0.0.1:8080
local id = os.getenv("SCENE_ID") or ""
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = '{"scene_id": "' .. id .. '", "start": {"joints": [1.11, 1.23, -0.13, -4.07, 0.0]},'
    .. ' "goal": {"joints": [1.57, 1.02, -1.82, -1.82, 0.0]}}'
