"""The scheduler's parts, without ROS: what a request is and what answers it (`requests`),
one request's plan (`planning`), the state, the answers and the deadline thread (`base`);
`ehaco_ros.scheduler` holds the `Scheduler` and imports every public name of them."""
