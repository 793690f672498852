#include "client/app/view/script.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

std::vector<Action> read_script(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in) throw UsageError("--script " + path.string() + ": cannot read");
    std::vector<Action> actions;
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
        ++number;
        std::istringstream words(line);
        std::string verb;
        if (!(words >> verb) || verb[0] == '#') continue;
        Action act;
        bool ok = true;
        if (verb == "wait") {
            std::string what;
            ok = bool(words >> what);
            if (ok && what == "done") {
                // wait done [MS]: the stream complete (or stopped), at most MS (default 60 s).
                act.kind = Action::Kind::wait_done;
                act.a = 60000;
                std::string ms;
                if (words >> ms) {
                    std::istringstream number(ms);
                    ok = bool(number >> act.a) && act.a >= 0 && std::isfinite(act.a);
                }
            } else if (ok) {
                act.kind = Action::Kind::wait;
                std::istringstream number(what);
                std::string rest;
                ok = bool(number >> act.a) && !(number >> rest) && act.a >= 0;
            }
        } else if (verb == "click") {
            act.kind = Action::Kind::click;
            ok = bool(words >> act.a >> act.b);
        } else if (verb == "drag") {
            act.kind = Action::Kind::drag;
            ok = bool(words >> act.a >> act.b >> act.c >> act.d);
            // Then optionally MS and "shift", in that order.
            std::string word;
            if (ok && words >> word) {
                std::istringstream number(word);
                double ms = 0;
                std::string rest;
                if (number >> ms && !(number >> rest)) {
                    act.ms = ms;
                    ok = ms >= 0;
                    if (!(words >> word)) word.clear();
                }
                if (ok && !word.empty()) {
                    act.shift = word == "shift";
                    ok = act.shift;
                }
            }
        } else if (verb == "wheel") {
            act.kind = Action::Kind::wheel;
            ok = bool(words >> act.a) && act.a != 0 && std::isfinite(act.a);
        } else if (verb == "key") {
            std::string name;
            ok = bool(words >> name);
            const auto k = ok ? parse_key(name) : std::nullopt;
            ok = k.has_value();
            if (k) act.key = *k;
            act.kind = Action::Kind::key;
        } else if (verb == "screenshot") {
            act.kind = Action::Kind::screenshot;
            ok = bool(words >> act.text);
        } else if (verb == "quit") {
            act.kind = Action::Kind::quit;
        } else {
            ok = false;
        }
        std::string extra;
        if (!ok || (words >> extra)) {
            throw UsageError("--script " + path.string() + " line " + std::to_string(number) +
                             ": '" + line +
                             "': expected wait MS, wait done [MS], click X Y, drag X0 Y0 X1 Y1 [MS] [shift], "
                             "wheel N, key NAME, screenshot FILE or quit");
        }
        if (act.kind != Action::Kind::screenshot) act.text = line.substr(line.find(verb));
        actions.push_back(act);
    }
    return actions;
}

}  // namespace fovea::client::view::detail
