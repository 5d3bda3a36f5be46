"""The scheduler's parts: the requests and their answers (`requests`); `ehaco_ros.scheduler`
holds the `Scheduler` and imports every public name of them."""
