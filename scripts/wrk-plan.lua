-- wrk script for armplan's routes.
--
--   BODIES=bodies.jsonl wrk -t2 -c32 -d20s -s scripts/wrk-plan.lua http://127.0.0.1:8080/v1/plan
--     POSTs the file's lines (one JSON body each) in turn; every connection starts at its
--     own offset, so no body is sent twice in a row and a run of N requests sends N
--     distinct bodies while N <= lines.
--   SCENE_ID=... wrk -t2 -c32 -d20s -s scripts/wrk-plan.lua http://127.0.0.1:8080
--     POSTs the paper's query to /v1/plan on a prepared scene (the old, single body).
--   GET=1 wrk ... -s scripts/wrk-plan.lua http://127.0.0.1:8080/healthz
--     GETs the URL (the same per-response accounting, so the client costs the same).
--   MAX_REQUESTS=N (with WRK_THREADS=t, the -t value) stops each thread after N/t
--     answers, so a run is bounded in requests as well as in time (-d).
--
-- At the end it prints one line `WRK_JSON {...}` with requests, duration, throughput,
-- latency percentiles (us), status counts (2xx; 503 with a numeric `Retry-After`, the
-- documented overload answer; 503 without one; other), socket errors and timeouts, and
-- the median and p99 of the server-side plan time (`timing_us.total`, from answers that
-- carry it).
local bodies = {}
local next_index = 1
-- Globals: done() reads them from every thread with thread:get.
counts = { ok = 0, s503 = 0, s503_bare = 0, other = 0 }
server_us = {}
local threads = {}

local body_file = os.getenv("BODIES")
local max_per_thread = nil
local use_get = os.getenv("GET") == "1"
local is_batch = false

function setup(thread)
    thread:set("tid", #threads)
    table.insert(threads, thread)
end

function init(args)
    is_batch = string.find(wrk.path, "/batch", 1, true) ~= nil
    local nthreads = tonumber(os.getenv("WRK_THREADS") or "2")
    local max = tonumber(os.getenv("MAX_REQUESTS") or "")
    if max then
        max_per_thread = math.max(1, math.floor(max / nthreads))
    end
    if body_file and body_file ~= "" then
        for line in io.lines(body_file) do
            if #line > 0 then
                table.insert(bodies, line)
            end
        end
        if #bodies == 0 then
            error("no bodies in " .. body_file)
        end
        -- Threads start far apart in the list.
        next_index = (math.floor(#bodies * (tid or 0) / nthreads) % #bodies) + 1
    end
end

local paper = nil
local id = os.getenv("SCENE_ID")
if id and id ~= "" then
    paper = '{"scene_id": "' .. id .. '", "start": {"joints": [1.11, 1.23, -0.13, -4.07, 0.0]},'
        .. ' "goal": {"joints": [1.57, 1.02, -1.82, -1.82, 0.0]}}'
end

local headers = { ["Content-Type"] = "application/json" }

function request()
    if use_get then
        return wrk.format("GET", nil, {})
    end
    local body
    if #bodies > 0 then
        body = bodies[next_index]
        next_index = next_index % #bodies + 1
    else
        body = paper
    end
    local path = nil
    if paper and #bodies == 0 and (wrk.path == "/" or wrk.path == "") then
        path = "/v1/plan"
    end
    return wrk.format("POST", path, headers, body)
end

function response(status, headers, body)
    if status >= 200 and status < 300 then
        counts.ok = counts.ok + 1
        -- The server-side time of the answer (`timing_us.total`). A plan answer has it
        -- near its end (after the path): search only the tail, so the client's cost does
        -- not grow with the path. A batch answer has one per query: take them all.
        if is_batch then
            for v in string.gmatch(body, '"timing_us":{"total":(%d+)') do
                server_us[#server_us + 1] = tonumber(v)
            end
        elseif #body > 64 then
            local _, _, v = string.find(body, '"timing_us":{"total":(%d+)', math.max(1, #body - 400))
            if v then
                server_us[#server_us + 1] = tonumber(v)
            end
        end
    elseif status == 503 then
        local retry = headers["retry-after"] or headers["Retry-After"]
        if retry and string.match(retry, "^%s*%d+%s*$") then
            counts.s503 = counts.s503 + 1
        else
            counts.s503_bare = counts.s503_bare + 1
        end
    else
        counts.other = counts.other + 1
    end
    if max_per_thread and counts.ok + counts.s503 + counts.s503_bare + counts.other >= max_per_thread then
        wrk.thread:stop()
    end
end

function done(summary, latency, requests)
    local ok, s503, s503_bare, other = 0, 0, 0, 0
    local all = {}
    for _, t in ipairs(threads) do
        local c = t:get("counts")
        ok, s503, other = ok + c.ok, s503 + c.s503, other + c.other
        s503_bare = s503_bare + c.s503_bare
        local s = t:get("server_us")
        for i = 1, #s do
            all[#all + 1] = s[i]
        end
    end
    table.sort(all)
    local function pct(v, p)
        if #v == 0 then
            return -1
        end
        return v[math.max(1, math.ceil(#v * p))]
    end
    local secs = summary.duration / 1e6
    local e = summary.errors
    print(string.format(
        'WRK_JSON {"requests": %d, "duration_s": %.3f, "rps": %.1f, '
        .. '"p50_us": %d, "p90_us": %d, "p99_us": %d, "p999_us": %d, "max_us": %d, '
        .. '"ok": %d, "s503": %d, "s503_bare": %d, "other": %d, '
        .. '"socket_errors": %d, "timeouts": %d, '
        .. '"server_n": %d, "server_p50_us": %d, "server_p99_us": %d}',
        summary.requests, secs, summary.requests / secs,
        latency:percentile(50), latency:percentile(90), latency:percentile(99),
        latency:percentile(99.9), latency.max,
        ok, s503, s503_bare, other,
        e.connect + e.read + e.write, e.timeout,
        #all, pct(all, 0.5), pct(all, 0.99)))
end
