-- Fixture for the `fms policy check` test: fails on the probe run at line 5.
return {
  name = "bad",
  act = function(ctx)
    return ctx.nothing.here
  end,
}
