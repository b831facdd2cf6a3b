#include <cstdio>
#include <stdexcept>

#include <linework/tasks/planner.hpp>

namespace linework::tasks {

namespace {

std::string lineOf(const models::SourceLocation& where) {
  return models::SourceLocation{where.file, where.line, 0}.str();
}

void throwFirstError(const CommandTable& table) {
  for (const auto& d : table.diagnostics)
    if (d.severity == Severity::Error) throw models::ParseError(d.where, d.message);
}

}  // namespace

const char* toString(PlannerState state) {
  switch (state) {
    case PlannerState::Idle:
      return "idle";
    case PlannerState::Running:
      return "running";
    case PlannerState::Paused:
      return "paused";
  }
  return "?";
}

const char* toString(TaskStatus status) {
  switch (status) {
    case TaskStatus::Succeeded:
      return "succeeded";
    case TaskStatus::Failed:
      return "failed";
    case TaskStatus::Aborted:
      return "aborted";
  }
  return "?";
}

std::string TaskReport::summary() const {
  std::string s;
  char buf[64];
  for (const auto& r : records) {
    std::snprintf(buf, sizeof buf, "%3zu %-12s %-10s %8.3f s  ", r.index + 1, r.command.c_str(),
                  toString(r.status), r.duration_s);
    s += buf + lineOf(r.where);
    if (!r.message.empty()) s += "  " + r.message;
    for (const auto& [k, v] : r.values) s += "  " + k + "=" + v;
    s += "\n";
  }
  std::snprintf(buf, sizeof buf, " (%zu commands, %.3f s)", records.size(), duration_s);
  s += (task.empty() ? std::string("command") : task) + ": " + toString(status) + buf;
  if (!message.empty()) s += ": " + message;
  s += "\n";
  return s;
}

TaskPlanner::TaskPlanner(const CommandRegistry& registry, SheetContext context,
                         CommandDispatcher& dispatcher, Options options)
    : registry_(registry),
      context_(std::move(context)),
      dispatcher_(dispatcher),
      options_(std::move(options)) {}

TaskPlanner::TaskPlanner(const CommandRegistry& registry, SheetContext context,
                         CommandDispatcher& dispatcher)
    : TaskPlanner(registry, std::move(context), dispatcher, Options{}) {}

CommandTable TaskPlanner::makeCommandTable(const std::string& task) const {
  const TaskDb db(options_.task_db);
  CommandTable table = readCommandTable(db.sheetPath(task), registry_, context_);
  table.task = task;
  return table;
}

CommandTable TaskPlanner::receive(std::string_view command, std::string_view contents) const {
  if (contents.find_first_of("\r\n") != std::string_view::npos ||
      command.find_first_of("\r\n") != std::string_view::npos)
    throw std::invalid_argument("a message is one line: '" + std::string(command) +
                                "' contents hold a line break");
  if (command == "TaskInstruction") {
    std::string task(contents);
    while (!task.empty() && (task.back() == ' ' || task.back() == '\t')) task.pop_back();
    while (!task.empty() && (task.front() == ' ' || task.front() == '\t')) task.erase(0, 1);
    if (task.empty()) throw std::invalid_argument("TaskInstruction names no task");
    CommandTable table = makeCommandTable(task);
    throwFirstError(table);
    return table;
  }
  std::string text(command);
  if (!contents.empty()) {
    text.push_back('/');
    text.append(contents);
  }
  CommandTable table = buildCommandTable(text, "<message>", registry_, context_);
  throwFirstError(table);
  if (table.commands.empty())
    throw models::ParseError({"<message>", 1, 1}, "the message holds no command");
  return table;
}

TaskReport TaskPlanner::run(std::string_view command, std::string_view contents) {
  return execute(receive(command, contents));
}

TaskReport TaskPlanner::execute(const CommandTable& table) {
  throwFirstError(table);
  CancelToken token;
  Observer observer;
  {
    std::lock_guard lock(mutex_);
    observer = observer_;
    if (executing_)
      throw std::logic_error("TaskPlanner::execute: another command table is running");
    executing_ = true;
    paused_ = options_.start_paused;
    aborted_ = false;
    step_credits_ = 0;
    current_ = 0;
    cancel_ = token;
    state_ = PlannerState::Running;
  }
  cv_.notify_all();

  TaskReport report;
  report.task = table.task;
  report.source_file = table.source_file;
  for (std::size_t i = 0; i < table.commands.size(); ++i) {
    CommandRecord r;
    r.index = i;
    r.command = table.commands[i].command;
    r.agent = table.commands[i].agent;
    r.where = table.commands[i].where;
    report.records.push_back(std::move(r));
  }
  using Clock = std::chrono::steady_clock;
  const auto task_start = Clock::now();
  for (std::size_t i = 0; i < table.commands.size(); ++i) {
    const CommandLine& line = table.commands[i];
    CommandRecord& record = report.records[i];
    {
      std::unique_lock lock(mutex_);
      current_ = i;
      while (paused_ && step_credits_ == 0 && !aborted_) {
        if (state_ != PlannerState::Paused) {
          state_ = PlannerState::Paused;
          cv_.notify_all();
        }
        cv_.wait(lock);
      }
      if (aborted_) {
        report.status = TaskStatus::Aborted;
        report.stopped_at = i;
        report.message = lineOf(line.where) + ": aborted before " + line.command;
        break;
      }
      if (paused_ && step_credits_ > 0) --step_credits_;
      state_ = PlannerState::Running;
    }
    cv_.notify_all();
    if (observer) observer(record, false);
    const auto t0 = Clock::now();
    CommandResult result;
    try {
      result = dispatcher_.dispatch(line, token);
    } catch (const std::exception& e) {
      result = CommandResult::failure(e.what());
    } catch (...) {
      result = CommandResult::failure("unknown exception");
    }
    record.duration_s = std::chrono::duration<double>(Clock::now() - t0).count();
    record.status = result.status;
    record.message = std::move(result.message);
    record.values = std::move(result.values);
    if (observer) observer(record, true);
    bool abort_requested = false;
    {
      std::lock_guard lock(mutex_);
      abort_requested = aborted_;
    }
    if (record.status != CommandStatus::Succeeded) {
      const bool aborted = record.status == CommandStatus::Aborted || abort_requested;
      if (aborted)
        record.status = CommandStatus::Aborted;
      else
        record.status = CommandStatus::Failed;  // a handler's Skipped stops the task too
      report.status = aborted ? TaskStatus::Aborted : TaskStatus::Failed;
      report.stopped_at = i;
      report.message = lineOf(line.where) + ": " + line.command +
                       (aborted ? " aborted" : " failed") +
                       (record.message.empty() ? std::string() : ": " + record.message);
      break;
    }
  }
  report.duration_s = std::chrono::duration<double>(Clock::now() - task_start).count();
  {
    std::lock_guard lock(mutex_);
    executing_ = false;
    paused_ = false;
    step_credits_ = 0;
    current_ = 0;
    cancel_.reset();
    state_ = PlannerState::Idle;
  }
  cv_.notify_all();
  return report;
}

void TaskPlanner::pause() {
  {
    std::lock_guard lock(mutex_);
    paused_ = true;
    step_credits_ = 0;
  }
  cv_.notify_all();
}

void TaskPlanner::resume() {
  {
    std::lock_guard lock(mutex_);
    paused_ = false;
    step_credits_ = 0;
  }
  cv_.notify_all();
}

void TaskPlanner::step() {
  {
    std::lock_guard lock(mutex_);
    if (state_ == PlannerState::Paused)
      ++step_credits_;
    else
      paused_ = true;
  }
  cv_.notify_all();
}

void TaskPlanner::abort() {
  {
    std::lock_guard lock(mutex_);
    aborted_ = true;
    if (cancel_) cancel_->cancel();
  }
  cv_.notify_all();
}

PlannerState TaskPlanner::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

std::size_t TaskPlanner::currentIndex() const {
  std::lock_guard lock(mutex_);
  return current_;
}

bool TaskPlanner::waitForState(PlannerState wanted, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return state_ == wanted; });
}

void TaskPlanner::setObserver(Observer observer) {
  std::lock_guard lock(mutex_);
  observer_ = std::move(observer);
}

}  // namespace linework::tasks
