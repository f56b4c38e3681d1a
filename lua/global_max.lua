-- The "global-max" baseline of the paper's reference [1]: head for the most probable cell of
-- p_e(x_e(t+1) | Z^t) anywhere on the grid, by the offered move that brings the pursuer
-- closest to it (king-move distance, then straight-line distance; ties to the first action in
-- fms.ACTIONS order). Deterministic.
local P = {
  name = "global-max",
  params = {},
}

function P.act(ctx)
  local tx, ty = ctx.best_cell()
  local x, y = ctx.pursuer(ctx.me)
  local best, best_d, best_e = fms.STAY, math.huge, math.huge
  for a = 0, 8 do
    local nx, ny = ctx.step(x, y, a)
    if ctx.inside(nx, ny) then
      local d, e = ctx.dist(nx, ny, tx, ty), ctx.euclid(nx, ny, tx, ty)
      if d < best_d or (d == best_d and e < best_e) then
        best, best_d, best_e = a, d, e
      end
    end
  end
  return best
end

return P
