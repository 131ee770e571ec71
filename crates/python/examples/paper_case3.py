"""The paper's Case 3 (J_side, μ = 0.1) on its 10×10 map, in ten lines; run from the
repository's root: python crates/python/examples/paper_case3.py"""
import ltl_irl

task = ltl_irl.Task.load("fixtures/paper/task.ron")
result = task.learn(case=3, mu=0.1)
for name, weight in zip(result.features, result.theta):
    print(f"{name:12} {weight:+.6f}")
sat = result.satisfaction
print(f"J = {result.j:.6f}, ȳ min {sat['min']:.6f}, mean {sat['mean']:.6f}, P_max mean {sat['p_max']['p_max_mean']:.6f}")
