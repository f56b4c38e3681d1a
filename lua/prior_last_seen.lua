-- A priori knowledge from the operator: "the evader was last seen near (x, y): it is within
-- radius r of there with probability p_near, and in the river valley (the west strip) with
-- probability p_valley". The rest of the grid keeps 1 - p_near - p_valley. The two regions
-- must not overlap (the host checks).
local Q = {
  name = "last-seen",
  params = { x = 8, y = 3, r = 2, p_near = 0.6, p_valley = 0.2, valley_width = 2 },
}

function Q.regions(grid)
  local p = Q.params
  return {
    { p = p.p_near, disc = { p.x, p.y, p.r } },
    { p = p.p_valley, rect = { 1, 1, p.valley_width, grid.height } },
  }
end

return Q
