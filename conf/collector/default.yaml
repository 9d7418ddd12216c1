# One worker process per core, each stepping num_envs / num_workers envs (fastest on 2 cores).
num_envs: ${env.num_envs}     # the paper's count for the task (60 Fetch, 40 PR2)
num_workers: 2                # num_envs must be divisible by it; 1 = step envs in this process
frames_per_batch: 3000        # a multiple of num_envs: 50 steps x 60 envs, one Fetch episode each
total_frames: 1002000         # 1M frames rounded up to whole batches: 334 of 3,000 (what TorchRL collected
                              # for 1,000,000 anyway, and said so in a warning at every start)
stagger: false                # true: the envs' episode clocks start apart (a random first-episode
                              # length each), not all resetting at once (batched backend; issue 26)
exact_resume: false           # true: each episode's start state and its batch's action sampling seeded by
                              # (seed, episode index), so a run resumed at a checkpoint collects what the
                              # uninterrupted run does (batched backend, stagger off, batches of whole
                              # episodes); false: a resumed collector is seeded anew with seed + frames
