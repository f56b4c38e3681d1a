-- A test policy for `fms peg fly`: every pursuer heads for the grid's centre cell and stays
-- there, so two helicopters are sent to one cell and only the avoidance term keeps them apart.
local P = {
  name = "converge",
  params = {},
}

function P.act(ctx)
  local tx, ty = (ctx.width + 1) // 2, (ctx.height + 1) // 2
  local x, y = ctx.pursuer(ctx.me)
  local best, best_d = fms.STAY, math.huge
  for a = 0, 8 do
    local nx, ny = ctx.step(x, y, a)
    if ctx.inside(nx, ny) then
      local d = ctx.euclid(nx, ny, tx, ty)
      if d < best_d then
        best, best_d = a, d
      end
    end
  end
  return best
end

return P
