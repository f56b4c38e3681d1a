-- Operator objective: "search the area around the landing zone first". Cells inside the
-- rectangle get a weight that ramps from 1 up to 1 + gain over ramp_steps time steps; every
-- other cell keeps weight 1. Policies read it through ctx.weight / ctx.value.
local R = {
  name = "protect-area",
  params = { x1 = 1, y1 = 1, x2 = 4, y2 = 4, gain = 4.0, ramp_steps = 10 },
}

function R.weight(x, y, t)
  local p = R.params
  if x < p.x1 or x > p.x2 or y < p.y1 or y > p.y2 then
    return 1.0
  end
  return 1.0 + p.gain * math.min(1.0, t / p.ramp_steps)
end

return R
